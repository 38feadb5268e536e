"""``solve(..., terms="auto" | K, starts=N)``: the searches built on single solves.

:func:`planner.solvers.dispatch.solve` hands these options here with itself as the
single solve (``solve_one``), so this module and the ones it uses never import the
dispatcher: :mod:`planner.solvers.auto_terms` (add terms until J stops improving)
and :mod:`planner.solvers.multistart` (seeded starts on an executor).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from planner._checks import is_whole
from planner.exceptions import InvalidInputError
from planner.model.problem import Problem
from planner.model.result import Result
from planner.solvers.auto_terms import AutoTerms, SolveOne, solve_auto_terms
from planner.solvers.executor import check_workers
from planner.solvers.multistart import check_seed, check_starts, solve_multistart


def search(
    problem: Problem,
    solve_one: SolveOne,
    *,
    terms: int | str | None,
    max_terms: int,
    terms_tol: float,
    starts: int,
    seed: int,
    workers: int | None,
    client: Any,
    x0: np.ndarray | None,
    **options: Any,
) -> Result:
    """The plan ``solve_one`` finds with these search options (see :func:`planner.solve`)."""
    starts, seed = check_starts(starts), check_seed(seed)
    if workers is not None:
        check_workers(workers)
    auto = None
    if isinstance(terms, str) and terms == "auto":
        auto = AutoTerms(max_terms, terms_tol)
    elif terms is not None:
        if not is_whole(terms) or terms < 0:  # type: ignore[operator]
            raise InvalidInputError(f"terms must be a whole number >= 0 or 'auto', got {terms!r}")
        problem = replace(problem, terms=int(terms))  # type: ignore[arg-type]
    if starts == 1 and client is None:
        if auto is None:
            return solve_one(problem, x0=x0, **options)
        return solve_auto_terms(problem, solve_one, auto, x0=x0, **options)
    if x0 is not None:
        raise InvalidInputError("x0 is one start; with starts > 1 the starts are the cubic and seeded ones")
    return solve_multistart(
        problem, solve_one, starts, seed=seed, workers=workers, client=client, auto=auto, **options
    )
