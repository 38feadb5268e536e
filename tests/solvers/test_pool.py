"""planner.WorkerPool: worker processes kept across solve(starts=N) and batch calls, same results."""

from __future__ import annotations

import os

import numpy as np
import pytest

from planner import InvalidInputError, Problem, WorkerPool, batch, solve
from tests.solvers.conftest import Q0_DEG, QF_DEG  # the arm fixture's move
from tests.solvers.executor_tasks import pid_and_square


@pytest.fixture(scope="module")
def pool():
    with WorkerPool(2) as kept:
        yield kept


def test_the_pool_keeps_its_processes_between_runs(pool):
    first = pool.run(pid_and_square, list(range(5)))  # 5 would raise
    second = pool.run(pid_and_square, list(range(5)))
    assert [o.value[1] for o in first] == [x * x for x in range(5)]
    pids = {o.value[0] for o in first}
    assert pids == {o.value[0] for o in second}  # the same processes served both runs
    assert len(pids) <= 2 and os.getpid() not in pids


def test_multistart_on_a_pool_gives_the_serial_plan_twice(arm, pool):
    problem = Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5, terms=2)
    serial = solve(problem, starts=8, seed=0, workers=1)
    for _ in range(2):
        kept = solve(problem, starts=8, seed=0, pool=pool)
        assert [(s.index, s.cost, s.status) for s in kept.starts] == [
            (s.index, s.cost, s.status) for s in serial.starts
        ]
        np.testing.assert_array_equal(kept.x, serial.x)
    assert serial.cost == pytest.approx(37.57, abs=0.01)  # the better optimum (test_multistart.py)


def test_batch_on_a_pool_gives_the_local_results(arm, pool):
    problems = [Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG) * s, tf=1.5) for s in (0.5, 0.8, 1.0)]
    local = batch(problems, workers=1)
    kept = batch(problems, pool=pool)
    assert [i.status for i in kept] == ["success"] * 3
    for a, b in zip(local, kept, strict=True):
        np.testing.assert_array_equal(a.result.x, b.result.x)
        assert a.cost == b.cost


def test_a_pool_beside_workers_or_of_another_type_is_refused(arm, pool):
    problem = Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5)
    with pytest.raises(InvalidInputError, match=r"give pool .* not both"):
        solve(problem, starts=2, pool=pool, workers=2)
    with pytest.raises(InvalidInputError, match=r"pool must be a planner\.WorkerPool, got int"):
        solve(problem, starts=2, pool=2)


def test_a_closed_pool_says_so(arm):
    problem = Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5)
    closed = WorkerPool(2)
    closed.close()
    assert "closed" in repr(closed)
    with pytest.raises(InvalidInputError, match="this WorkerPool is closed; make a new one"):
        solve(problem, starts=2, pool=closed)
