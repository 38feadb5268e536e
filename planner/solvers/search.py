"""``solve(..., terms="auto" | K, starts=N)``: the searches built on single solves.

:func:`planner.solvers.dispatch.solve` hands these options here with itself as the
single solve (``solve_one``), so this module and the ones it uses never import the
dispatcher: :mod:`planner.solvers.auto_terms` (add terms until J stops improving)
and :mod:`planner.solvers.multistart` (seeded starts on an executor).
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner._checks import is_whole
from planner.exceptions import InvalidInputError
from planner.model.problem import Problem
from planner.model.result import Result
from planner.solvers.auto_terms import AutoTerms, SolveOne, solve_auto_terms
from planner.solvers.executor import check_workers
from planner.solvers.multistart import check_seed, check_starts, solve_multistart
from planner.solvers.pool import WorkerPool, check_pool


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
    pool: WorkerPool | None,
    x0: np.ndarray | None,
    **options: Any,
) -> Result:
    """The plan ``solve_one`` finds with these search options (see :func:`planner.solve`)."""
    starts, seed = check_starts(starts), check_seed(seed)
    if workers is not None:
        check_workers(workers)
    check_pool(pool, workers, client)
    auto = None
    if isinstance(terms, str) and terms == "auto":
        auto = AutoTerms(max_terms, terms_tol)
    elif terms is not None:
        if not is_whole(terms) or terms < 0:  # type: ignore[operator]
            raise InvalidInputError(f"terms must be a whole number >= 0 or 'auto', got {terms!r}")
        problem = replace(problem, terms=int(terms))  # type: ignore[arg-type]
    if starts == 1 and client is None:  # one start runs here (a pool is not needed)
        if auto is None:
            return solve_one(problem, x0=x0, **options)
        return solve_auto_terms(problem, solve_one, auto, x0=x0, **options)
    if x0 is not None:
        raise InvalidInputError("x0 is one start; with starts > 1 the starts are the cubic and seeded ones")
    if problem.custom_costs and (client is not None or pool is not None or check_workers(workers) > 1):
        if client is None:
            _check_sendable(problem.custom_costs)  # Dask serialises with cloudpickle: lambdas go too
        solve_one = WithCosts(solve_one, tuple(problem.custom_costs))
        problem = replace(problem, custom_costs=())  # its JSON document goes to the workers
    return solve_multistart(
        problem, solve_one, starts, seed=seed, workers=workers, client=client, pool=pool, auto=auto, **options
    )


@dataclass(frozen=True)
class WithCosts:
    """``solve_one`` with the problem's Python cost terms put back, in the worker.

    A problem travels to worker processes as its JSON document, which cannot hold
    callables; the terms travel beside it, pickled with this object.
    """

    solve_one: SolveOne
    custom_costs: tuple

    def __call__(self, problem: Problem, **options: Any) -> Result:
        return self.solve_one(replace(problem, custom_costs=self.custom_costs), **options)


def _check_sendable(costs: Any) -> None:
    """One line when the user's cost callables cannot be pickled to local worker processes."""
    try:
        pickle.dumps(tuple(costs))
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        names = ", ".join(c.name for c in costs)
        reason = " ".join(str(exc).split())
        raise InvalidInputError(
            f"the Python cost terms ({names}) cannot be sent to worker processes ({reason}): define their "
            "functions at the top level of a module (def, not a lambda or a nested function), or give "
            "workers=1 to run the starts in this process"
        ) from None
