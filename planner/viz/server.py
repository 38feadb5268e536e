"""meshcat's server as a child process that ends with its parent, even a SIGKILLed one.

meshcat starts its server in a session of its own and stops it only from an ``atexit``
hook, which a killed parent never runs: the server would live on, holding its ports.
:func:`start` runs the same server (``meshcat.servers.zmqserver``) through :func:`main`
here, which first ties the process to its parent: ``prctl(PR_SET_PDEATHSIG)`` on Linux
(the kernel sends SIGTERM when the parent dies) and, on every platform, a watchdog
thread that exits once the parent is gone (polled every WATCH_INTERVAL_S [s]).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from planner.exceptions import PlannerError

WATCH_INTERVAL_S = 0.2
PR_SET_PDEATHSIG = 1  # from <sys/prctl.h>


def tie_to_parent(parent: int) -> None:
    """End this process when process ``parent`` (its parent) ends."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_INTERVAL_S)
        os._exit(0)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def main(argv: list[str] | None = None) -> None:
    """``python -m planner.viz.server PARENT_PID [meshcat server options]``."""
    args = sys.argv[1:] if argv is None else argv
    tie_to_parent(int(args[0]))
    from meshcat.servers.zmqserver import main as serve

    sys.argv = ["meshcat-server", *args[1:]]
    serve()


def start() -> tuple[subprocess.Popen, str, str]:
    """Start the server tied to this process; returns (process, zmq_url, web_url)."""
    import meshcat
    from meshcat.servers.zmqserver import match_web_url, match_zmq_url

    env = dict(os.environ)
    roots = [str(Path(__file__).resolve().parents[2]), str(Path(meshcat.__file__).resolve().parents[1])]
    env["PYTHONPATH"] = os.pathsep.join([*roots, *filter(None, [env.get("PYTHONPATH")])])
    with tempfile.TemporaryFile() as errors:  # the server keeps its own handle on it
        proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "planner.viz.server", str(os.getpid())],
            stdout=subprocess.PIPE,
            stderr=errors,
            env=env,
            start_new_session=True,  # Ctrl-C in the terminal reaches us, and we stop the server
        )
        lines: list[str] = []
        while not lines or match_zmq_url(lines[-1]) is None:
            line = proc.stdout.readline().decode("utf-8").strip()  # type: ignore[union-attr]
            if not line and proc.poll() is not None:
                errors.seek(0)
                text = errors.read().decode("utf-8", errors="replace").strip()
                last = (text.splitlines() or ["no output"])[-1]
                raise PlannerError(f"the meshcat server exited at start (code {proc.returncode}): {last}")
            lines.append(line)
    zmq_url = match_zmq_url(lines[-1])
    web_url = match_web_url(proc.stdout.readline().decode("utf-8").strip())  # type: ignore[union-attr]
    return proc, zmq_url, web_url


if __name__ == "__main__":
    main()
