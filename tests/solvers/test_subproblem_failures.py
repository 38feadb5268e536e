"""No iteration lost to a QP subproblem the solvers fail on, on two real-arm cases that lost many.

A failed subproblem costs an iteration (the core raises its damping and tries again) and
the 10-100 ms the QP solvers spent failing. Both cases are bench_reliability's (seed 11);
their costs are the optima the solver reaches with or without the fixes (rel 1e-5).
"""

from __future__ import annotations

import pytest

import robots
from benchmarks.bench_reliability import SEED, problem
from benchmarks.common.moves import random_moves
from planner import solve
from planner.model.result import Status
from planner.solvers.qp_subproblem import Subproblem


@pytest.fixture
def outcomes(monkeypatch) -> list[bool]:
    """Whether each subproblem the solve poses is solved (the real method, observed)."""
    seen: list[bool] = []
    solve_qp = Subproblem.solve

    def observed(self, *args, **kwargs):
        step = solve_qp(self, *args, **kwargs)
        seen.append(step.ok)
        return step

    monkeypatch.setattr(Subproblem, "solve", observed)
    return seen


@pytest.mark.parametrize(
    ("name", "setting", "pair", "cost"),
    [
        # After certification a step crosses thousands of 23,076 near-duplicate state-box rows
        # next to the ends: adding a fixed number of rows per round, 5 subproblems ran out of rounds.
        ("ur10", "state_box", 2, 10416.2158),
        # On its goal equalities to 1e-10, the QP's slab |h + Jh d| <= v was as thin as the solvers'
        # tolerance: 167 of 492 subproblems failed (325 iterations; now 75).
        ("xarm7", "goal_pose", 0, 24.33345),
    ],
)
def test_every_subproblem_is_solved(outcomes, name, setting, pair, cost):
    robot = robots.load(name)
    q0, qf = random_moves(robot, pair + 1, SEED)[pair]
    res = solve(problem(robot, q0, qf, setting))
    assert res.status == Status.SUCCESS, res.message
    assert res.cost == pytest.approx(cost, rel=1e-5)
    assert outcomes and all(outcomes), f"{outcomes.count(False)} of {len(outcomes)} subproblems failed"
