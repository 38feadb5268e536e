"""Phase 1 (planner.solvers.feasibility): the least violation is certified on the dense grid too."""

from __future__ import annotations

import robots
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.model.result import Status


def test_velocity_limits_met_alone_are_not_blamed_alone():
    """kinova, a seeded move with the state box: velocity limits alone can be met (the plan without
    the box meets them), so the diagnosis must not say they cannot be met without the others.
    Phase 1 used to stop at the first point feasible at the samples, which broke the velocity
    limit between two of them (6e-4 rad/s): it now adds those instants and searches again.
    """
    robot = robots.load("kinova")
    q0, qf = random_moves(robot, 1, seed=5)[0]
    assert solve(Problem(robot, q0, qf, tf=2.0)).status == Status.SUCCESS  # velocity limits alone: met
    res = solve(Problem(robot, q0, qf, tf=2.0, state_box=True))
    assert res.status == Status.INFEASIBLE  # 6e-4 rad/s over, a local verdict (measured; not proven)
    assert "cannot be met together" in res.message and "even without" not in res.message
