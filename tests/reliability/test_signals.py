"""Signals, with real subprocesses: SIGTERM mid-write leaves no file, SIGKILL leaves no server.

- SIGTERM while a file is being written through the atomic writer, under the handler the
  CLI installs: exit 143, neither the target nor its temporary file remains (and, as a
  control, Python's default SIGTERM does leave the temporary file: what was fixed).
- SIGTERM while ``fourier-plan plot`` writes a large figure: the same.
- SIGKILL of ``fourier-plan replay``: its meshcat server process ends within seconds.
"""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.reliability.helpers import leftovers

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
START_TIMEOUT_S = 180  # a loaded machine imports pinocchio, matplotlib and meshcat slowly
GONE_WITHIN_S = 5

SLOW_WRITER = """
import sys, time
from planner._files import atomic_path
from planner.cli.app import Terminated, terminating_raises

def chunks():  # a slow generator: the write lasts until the test has sent its signal
    while True:
        time.sleep(0.01)
        yield "x" * 4096

def write():
    with atomic_path(sys.argv[1]) as tmp, open(tmp, "w") as f:
        for i, chunk in enumerate(chunks()):
            f.write(chunk)
            if i == 3:
                print("writing", flush=True)

if sys.argv[2] == "default":  # Python's own SIGTERM: the process dies on the spot
    write()
try:
    with terminating_raises():  # what fourier-plan's main does
        write()
except Terminated as exc:
    sys.exit(128 + exc.signum)
"""


class Lines:
    """The stdout lines of a process, read by a thread, so waiting for one can time out."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.queue: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, args=(proc,), daemon=True).start()

    def _read(self, proc: subprocess.Popen) -> None:
        for line in proc.stdout:  # type: ignore[union-attr]
            self.queue.put(line)

    def wait_for(self, text: str, timeout: float) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                line = self.queue.get(timeout=max(0.0, end - time.monotonic()))
            except queue.Empty:
                break
            if text in line:
                return line
        raise AssertionError(f"no line with {text!r} within {timeout} s")


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *args], cwd=cwd, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    proc.wait(timeout=30)


@pytest.mark.parametrize("handler", ["cli", "default"])
def test_sigterm_mid_write_leaves_no_temporary_file(handler, tmp_path):
    proc = _start("-c", SLOW_WRITER, str(tmp_path / "big.txt"), handler, cwd=tmp_path)
    try:
        Lines(proc).wait_for("writing", START_TIMEOUT_S)
        assert len(leftovers(tmp_path)) == 1  # the write is under way, in its temporary file
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=30)
    finally:
        _stop(proc)
    assert not (tmp_path / "big.txt").exists()
    if handler == "default":  # the failure that was fixed: killed on the spot, the .tmp stays
        assert code == -signal.SIGTERM and len(leftovers(tmp_path)) == 1
    else:
        assert code == 128 + signal.SIGTERM and leftovers(tmp_path) == []


def test_sigterm_during_plot_leaves_no_figure(files, tmp_path):
    plan = str(files / "plan.json")
    args = ("-m", "planner", "plot", plan, plan, plan, "--kind", "all", "--dpi", "400", "--out", "fig.png")
    proc = _start(*args, cwd=tmp_path)
    try:
        end = time.monotonic() + START_TIMEOUT_S
        while not leftovers(tmp_path):  # savefig is writing into the atomic writer's file
            assert proc.poll() is None, f"plot ended before its write was caught: {proc.stderr.read()}"
            assert time.monotonic() < end, "plot never started writing"
            time.sleep(0.005)
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=60)
        stderr = proc.stderr.read()  # type: ignore[union-attr]
    finally:
        _stop(proc)
    assert code == 128 + signal.SIGTERM, stderr
    assert "Traceback" not in stderr
    assert not (tmp_path / "fig.png").exists() and leftovers(tmp_path) == []


def _children(pid: int) -> list[int]:
    """Live child processes of ``pid`` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _is_server(pid: int) -> bool:
    """True for a meshcat server process (ours, or meshcat's own way of starting one)."""
    try:
        command = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
    return b"planner.viz.server" in command or b"meshcat.servers.zmqserver" in command


def _alive(pid: int) -> bool:
    """True while ``pid`` runs (a zombie waiting for its new parent to reap it counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds the server through /proc")
def test_sigkilled_replay_leaves_no_meshcat_server(files, tmp_path):
    proc = _start("-m", "planner", "replay", str(files / "plan.json"), cwd=tmp_path)
    servers: list[int] = []
    try:
        Lines(proc).wait_for("meshcat viewer:", START_TIMEOUT_S)
        servers = [p for p in _children(proc.pid) if _is_server(p)]
        assert len(servers) == 1 and _alive(servers[0])
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        end = time.monotonic() + GONE_WITHIN_S
        while _alive(servers[0]) and time.monotonic() < end:
            time.sleep(0.05)
        assert not _alive(servers[0]), f"the meshcat server outlived its killed parent by {GONE_WITHIN_S} s"
    finally:
        _stop(proc)
        for pid in servers:  # never leave one behind, even when the test fails
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


KILLED_PARENT_SCRIPT = """
import sys
import robots
from planner import Problem, solve

if __name__ == "__main__":
    q0, qf = [0, -1.2, 1, -1.4, -1.5, 0], [0.6, -1, 0.8, -1.2, -1.3, 0.3]
    problem = Problem(robots.load("ur5"), q0, qf, tf=2.0)
    print("solving", flush=True)
    solve(problem, starts=16, workers=2)
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds the workers through /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killed_library_caller_leaves_no_worker_processes(sig, tmp_path):
    """A script using ``solve(starts=N)`` killed mid-run: its forkserver and workers end too."""
    script = tmp_path / "plan_many.py"
    script.write_text(KILLED_PARENT_SCRIPT)
    proc = _start(str(script), cwd=tmp_path)
    family: list[int] = []
    try:
        Lines(proc).wait_for("solving", START_TIMEOUT_S)
        end = time.monotonic() + START_TIMEOUT_S
        while not any(_children(p) for p in _children(proc.pid)):  # the forkserver has forked a worker
            assert proc.poll() is None, proc.stderr.read()  # type: ignore[union-attr]
            assert time.monotonic() < end, "no worker process started"
            time.sleep(0.05)
        family = _descendants(proc.pid)
        proc.send_signal(sig)
        proc.wait(timeout=30)
        end = time.monotonic() + GONE_WITHIN_S
        while any(_alive(p) for p in family) and time.monotonic() < end:
            time.sleep(0.05)
        assert not [p for p in family if _alive(p)], (
            f"worker processes outlived their killed parent by {GONE_WITHIN_S} s"
        )
    finally:
        _stop(proc)
        for pid in family:  # never leave one behind, even when the test fails
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def _descendants(pid: int) -> list[int]:
    """Every live process below ``pid``."""
    out, todo = [], [pid]
    while todo:
        kids = _children(todo.pop())
        out += kids
        todo += kids
    return out
