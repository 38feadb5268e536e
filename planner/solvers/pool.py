"""``WorkerPool``: local worker processes kept across ``solve(..., starts=N)`` and ``batch`` calls.

Each call with ``workers=W`` starts its own processes and ends them when it
returns: a new process costs its start (0.1 s from a warm forkserver, seconds
from a cold one, which imports Pinocchio and scipy) and then loads the robot
(:mod:`planner.solvers.rebuild`: milliseconds, but seconds when collision checks
need its meshes: ur5 1 s, z1 3 s). A program that plans many moves keeps one pool
instead, and only its first call pays::

    with planner.WorkerPool(2) as pool:
        for problem in moves:
            plan = planner.solve(problem, starts=16, pool=pool)

The processes start in the background when the pool is made, and end at
:meth:`WorkerPool.close` (or the ``with`` block's end). Results are the same as with
``workers=W`` (each task runs alone, with one BLAS thread). A worker that dies is
handled as with ``workers``; the pool then starts new processes for the next call.
"""

from __future__ import annotations

import threading
from contextlib import AbstractContextManager, nullcontext
from typing import Any

from planner.exceptions import InvalidInputError
from planner.solvers.executor import Executor, ProcessExecutor, make_executor


class WorkerPool(ProcessExecutor):
    """``workers`` local worker processes (default: all cores), kept until :meth:`close`."""

    def __init__(self, workers: int | None = None, start_method: str | None = None) -> None:
        super().__init__(workers, start_method, caller=False)
        self._closed = False
        self._live = self._pool(self.processes)
        self._boot = threading.Thread(target=self._warm, args=(self._live,), daemon=True)
        self._boot.start()  # the processes start while the caller builds its problems

    def _shared_pool(self):
        if self._closed:
            raise InvalidInputError("this WorkerPool is closed; make a new one")
        return super()._shared_pool()

    def close(self) -> None:
        """End the worker processes; the pool cannot be used afterwards."""
        self._closed = True
        super().close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else "running"
        return f"WorkerPool(workers={self.workers}, start_method={self.start_method!r}, {state})"


def check_pool(pool: object, workers: int | None, client: Any) -> None:
    """InvalidInputError unless ``pool`` is None or a WorkerPool given without workers / client."""
    if pool is None:
        return
    if not isinstance(pool, WorkerPool):
        raise InvalidInputError(f"pool must be a planner.WorkerPool, got {type(pool).__name__}")
    if workers is not None or client is not None:
        raise InvalidInputError("give pool (kept worker processes), or workers / client, not both")


def executor_for(
    workers: int | None, client: Any, pool: WorkerPool | None, caller: bool = False
) -> AbstractContextManager[Executor]:
    """The executor of one call: ``pool`` as it is (left running), else a new one closed at the end."""
    check_pool(pool, workers, client)
    return make_executor(workers, client, caller=caller) if pool is None else nullcontext(pool)
