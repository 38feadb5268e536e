"""``fourier-plan``: plan optimal joint trajectories from the command line.

Exit codes: 0 success; 1 the plan failed or did not converge (unless
``--accept-unconverged``); 2 bad input; 130 Ctrl-C; 128 + N a termination signal N
(143 for SIGTERM). Errors are one line on stderr, never a traceback. A signal ends the
command like Ctrl-C does, so an output being written is removed, never left half-written.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from planner.cli.commands import EXIT_USAGE
from planner.cli.interrupts import Terminated, terminating_raises
from planner.cli.parser import build_parser
from planner.exceptions import PlannerError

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
