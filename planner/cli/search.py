"""Options of ``fourier-plan plan`` for better optima: ``--terms auto``, multi-start, its workers.

    --terms auto [--max-terms 8] [--terms-tol 1e-4]   add terms until J stops improving
    --starts N [--seed S] [--workers W | --scheduler tcp://HOST:PORT]

Bad values are argparse errors (one line, exit 2) naming the value and what is allowed.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from typing import Any

from planner.exceptions import InvalidInputError

DEFAULT_MAX_TERMS, DEFAULT_TERMS_TOL = 8, 1e-4  # as planner.solvers.auto_terms (kept import-free)


def whole_at_least(minimum: int):
    """argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {value}")
        return value

    return parse


def terms_value(text: str) -> int | str:
    """argparse type of --terms: a whole number >= 0 or 'auto'."""
    if text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0 or 'auto', got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0 or 'auto', got {value}")
    return value


def tolerance(text: str) -> float:
    """argparse type: a finite number >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def add_search_arguments(p: argparse.ArgumentParser) -> None:
    """--max-terms, --terms-tol, --starts, --seed, --workers, --scheduler (``--terms`` is shared)."""
    g = p.add_argument_group("better optima: --terms auto and multi-start")
    g.add_argument(
        "--max-terms", type=whole_at_least(1), metavar="K",
        help=f"--terms auto: at most K terms (default {DEFAULT_MAX_TERMS})",
    )  # fmt: skip
    g.add_argument(
        "--terms-tol", type=tolerance, metavar="R",
        help=f"--terms auto: stop when J falls by less than R, relative (default {DEFAULT_TERMS_TOL:g})",
    )  # fmt: skip
    g.add_argument(
        "--starts", type=whole_at_least(1), default=1, metavar="N",
        help="solve from the cubic guess and N-1 seeded perturbations, keep the best (default 1)",
    )  # fmt: skip
    g.add_argument(
        "--seed", type=whole_at_least(0), default=0, metavar="S", help="seed of the starts (default 0)"
    )
    g.add_argument(
        "--workers",
        type=whole_at_least(1),
        metavar="W",
        help="worker processes for --starts (default: cores)",
    )
    g.add_argument(
        "--scheduler", metavar="ADDRESS", help="run the --starts on the Dask cluster at tcp://HOST:PORT"
    )


SEARCH_KEYS = ("terms", "max_terms", "terms_tol")  # a problem file's terms = "auto" options


def search_options(args: argparse.Namespace, file: dict | None = None) -> dict[str, Any]:
    """solve() keywords of the options (without ``client``); InvalidInputError for a bad combination.

    ``file``: a problem file's solver options; its terms = "auto" (with max_terms, terms_tol)
    applies unless ``--terms K`` is given, and the flags override its values.
    """
    file = {k: v for k, v in (file or {}).items() if k in SEARCH_KEYS}
    auto = args.terms == "auto" or (args.terms is None and file.get("terms") == "auto")
    if not auto and (args.max_terms is not None or args.terms_tol is not None):
        raise InvalidInputError("--max-terms and --terms-tol need --terms auto")
    if args.workers is not None and args.scheduler:
        raise InvalidInputError("give --workers (local processes) or --scheduler (Dask), not both")
    if args.starts == 1 and (args.workers is not None or args.scheduler):
        raise InvalidInputError("--workers and --scheduler spread the starts: give --starts N with N > 1")
    out: dict[str, Any] = {}
    if auto:
        out["terms"] = "auto"
        top, tol = file.get("max_terms", DEFAULT_MAX_TERMS), file.get("terms_tol", DEFAULT_TERMS_TOL)
        out["max_terms"] = top if args.max_terms is None else args.max_terms
        out["terms_tol"] = tol if args.terms_tol is None else args.terms_tol
    if args.starts > 1:
        out.update(starts=args.starts, seed=args.seed, workers=args.workers)
    return out


@contextmanager
def scheduler_client(address: str | None):
    """A Dask client of ``address`` for the block (None: no client), closed afterwards."""
    if not address:
        yield None
        return
    from planner.solvers.executor import connect

    client = connect(address)
    try:
        yield client
    finally:
        client.close()


def warm_start_plan(path: str, problem, search: dict[str, Any]):
    """The Result of ``--warm-start PATH`` for ``problem``; one line saying what differs, else.

    Allowed: a plan of the same robot, the same joints (in order), as many Fourier terms
    or fewer (the missing ones start at 0; 1 with ``--terms auto``, whose search starts at
    K = 1) and the same free variables (free final time, end-effector goal); boundary
    values, tf, limits and costs may differ. Not with ``--starts N`` (the starts are the
    cubic and seeded ones).
    """
    from planner.model.result import Result
    from planner.nlp.program import NLP

    if search.get("starts", 1) > 1:
        raise InvalidInputError(
            "--warm-start is one start; --starts N makes its own (the cubic and N-1 seeded ones): give one"
        )
    plan = Result.load(path)
    robot = problem.robot.source or problem.robot.name
    allowed = "a plan of the same robot and joints, with as many terms or fewer"
    if plan.robot != robot:
        raise InvalidInputError(f"--warm-start '{path}' is a plan for robot {plan.robot}, this problem "
                                f"plans {robot}: give {allowed}")  # fmt: skip
    if tuple(plan.joints) != tuple(problem.robot.joints):
        raise InvalidInputError(
            f"--warm-start '{path}' plans joints {', '.join(plan.joints)}; this problem plans "
            f"{', '.join(problem.robot.joints)}: give {allowed} (same order)"
        )
    terms = plan.trajectory.fourier_terms
    wanted = 1 if search.get("terms") == "auto" else problem.terms
    if terms > wanted:
        why = " (--terms auto starts at K = 1)" if search.get("terms") == "auto" else ""
        raise InvalidInputError(
            f"--warm-start '{path}' has K = {terms} Fourier terms, this problem K = {wanted}{why}: "
            f"give --terms {terms} or more, or a plan with at most {wanted} term{'s' if wanted != 1 else ''}"
        )
    nx = NLP(problem.with_terms(terms)).nx
    if plan.x.size != nx:
        raise InvalidInputError(
            f"--warm-start '{path}' has {plan.x.size} decision variables, this problem {nx}: the free "
            "final time (--tf-max), an end-effector goal and fixed boundary accelerations must be as in "
            "the plan"
        )
    return plan
