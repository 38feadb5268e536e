"""``fourier-plan``: plan optimal joint trajectories from the command line.

Exit codes: 0 success; 1 the plan failed or did not converge (unless
``--accept-unconverged``); 2 bad input; 130 Ctrl-C; 128 + N a termination signal N
(143 for SIGTERM). Errors are one line on stderr, never a traceback. A signal ends the
command like Ctrl-C does, so an output being written is removed, never left half-written.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence

from planner.cli.commands import EXIT_USAGE
from planner.cli.parser import build_parser
from planner.exceptions import PlannerError

TERMINATING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM/SIGHUP: cleanup written for Ctrl-C runs for them too."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def terminating_raises() -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only).

    Python's default for them is to die at once, skipping ``finally`` blocks, so the atomic
    writer's temporary file would be left behind. The previous handlers come back after.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_terminated) for s in TERMINATING}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


OPTIONAL = {"meshcat": "viz", "matplotlib": "viz"}  # optional module -> the extra that installs it


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: run a subcommand, turn user errors into one line and exit 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with terminating_raises():
            return args.func(args)
    except PlannerError as exc:
        print(f"fourier-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Terminated as exc:
        return 128 + exc.signum
    except ModuleNotFoundError as exc:  # meshcat / matplotlib without the viz extra
        root = (exc.name or "").split(".")[0]
        if root not in OPTIONAL:
            raise
        print(
            f"fourier-plan: error: {args.command} needs {root}, which is not installed: "
            f"pip install 'fourier-planner[{OPTIONAL[root]}]'",
            file=sys.stderr,
        )
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. piped into head: stop quietly, like other command-line tools
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown from flushing
        return 141


if __name__ == "__main__":
    sys.exit(main())
