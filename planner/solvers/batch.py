"""``batch(problems)``: plan many problems on local worker processes or a Dask cluster.

Each problem travels as its saved document (:meth:`Problem.to_dict`, the format
of ``Problem.save``) and is rebuilt where it is solved, each robot loaded once per
worker (:mod:`planner.solvers.rebuild`); a
problem that raises there (an unknown robot, a bad field) or whose worker dies
becomes a ``failed`` item with its message, and the others are unaffected.
Items come back in the order of ``problems`` whatever the number of workers,
and each is reported to ``on_item`` as soon as it finishes (the CLI writes its
trajectory file then, so an interrupted batch keeps what had finished).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from planner.model.problem import Problem
from planner.model.result import Result
from planner.solvers.dispatch import solve
from planner.solvers.executor import Outcome
from planner.solvers.pool import WorkerPool, executor_for
from planner.solvers.rebuild import problem_of

FAILED = "failed"


@dataclass(frozen=True)
class BatchItem:
    """One problem of a batch: its Result, or why there is none.

    ``status`` is the Result's status, or "failed" when the problem raised or its
    worker died (``result`` is then None); ``cost`` is in the cost's unit (nan
    without a result), ``solve_time_s`` in [s].
    """

    index: int
    name: str
    status: str
    cost: float
    solve_time_s: float
    message: str
    result: Result | None = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        """True when the plan succeeded."""
        return self.result is not None and self.result.success

    def to_dict(self) -> dict:
        """Summary row: problem, status, cost, solve_time_s, message."""
        return {
            "problem": self.name, "status": self.status,
            "cost": self.cost if math.isfinite(self.cost) else None,
            "solve_time_s": self.solve_time_s, "message": self.message,
        }  # fmt: skip


@dataclass(frozen=True)
class BatchTask:
    """One problem as sent to a worker: its document, or why it has none (then it fails there)."""

    document: dict | None
    solve_one: Callable[..., Result]
    options: dict = field(default_factory=dict)
    error: str | None = None


def run_problem(task: BatchTask) -> Result:
    """Rebuild the problem and solve it; runs in a worker."""
    if task.error is not None:
        raise ValueError(task.error)
    problem = problem_of(task.document)  # robots loaded once per worker (planner.solvers.rebuild)
    search = Problem.search_options(task.document)  # a document's terms = "auto"
    return task.solve_one(problem, **{**task.options, **search})


def item_of(outcome: Outcome, name: str) -> BatchItem:
    """The BatchItem of a task's Outcome."""
    if not outcome.ok:
        return BatchItem(outcome.index, name, FAILED, math.nan, 0.0, outcome.error or "")
    r: Result = outcome.value
    return BatchItem(outcome.index, name, r.status, float(r.cost), float(r.solve_time_s), r.message, r)


def batch_items(
    problems: Sequence[Problem | dict | str],
    solve_one: Callable[..., Result],
    *,
    client: Any = None,
    workers: int | None = None,
    pool: WorkerPool | None = None,
    names: Sequence[str] | None = None,
    on_item: Callable[[BatchItem], None] | None = None,
    **options,
) -> list[BatchItem]:
    """Plan every problem with ``solve_one(problem, **options)``; see the module docstring.

    Args:
        problems: Problems, their documents (dicts), or a message string standing for
            a problem that could not be read (it becomes a failed item).
        solve_one: the single solve.
        client: a ``dask.distributed.Client``; default local worker processes.
        workers: local worker processes (default: all cores; 1: this process).
        pool: a :class:`~planner.solvers.pool.WorkerPool` kept by the caller instead.
        names: one name per problem for the items (default "problem-<i>").
        on_item: called with each item as soon as it finishes (any order).
        options: passed to every solve (method, maxiter, ...).
    """
    names = [f"problem-{i}" for i in range(len(problems))] if names is None else list(names)
    if len(names) != len(problems):
        raise ValueError(f"names has {len(names)} entries for {len(problems)} problems")
    tasks = []
    for p in problems:
        if isinstance(p, str):
            tasks.append(BatchTask(None, solve_one, options, error=p))
        else:
            tasks.append(BatchTask(p.to_dict() if isinstance(p, Problem) else p, solve_one, options))

    def report(outcome: Outcome) -> None:
        if on_item is not None:
            on_item(item_of(outcome, names[outcome.index]))

    with executor_for(workers, client, pool) as executor:
        outcomes = executor.run(run_problem, tasks, on_outcome=report)
    return [item_of(o, names[o.index]) for o in outcomes]


def batch(
    problems: Sequence[Problem | dict],
    client: Any = None,
    workers: int | None = None,
    pool: WorkerPool | None = None,
    **options,
) -> list[BatchItem]:
    """Plan many problems with :func:`planner.solve` (``options``: method, maxiter, ...), in order.

    Local worker processes by default (all cores; ``workers=1``: this process), the
    processes of ``pool`` (a :class:`planner.WorkerPool`, left running), or the Dask
    cluster of ``client`` (a ``dask.distributed.Client``). A problem that raises or
    whose worker dies is a ``failed`` item; the others are still planned.
    """
    return batch_items(problems, solve, client=client, workers=workers, pool=pool, **options)
