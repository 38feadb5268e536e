"""Torque limits by continuation (planner.solvers.kinematic_first): plan without them, then with them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import robots
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.model.result import Status

UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])


@pytest.fixture(scope="module")
def ur5_problem():
    return Problem(robots.load("ur5"), *UR5_MOTION, tf=2.0)


@pytest.fixture(scope="module")
def unlimited(ur5_problem):
    return solve(replace(ur5_problem, torque_limits=False))


def test_idle_torque_limits_give_the_plan_without_them(ur5_problem, unlimited):
    """The URDF's effort limits are far from the README plan's torques: the first stage is the answer."""
    res = solve(ur5_problem)
    assert res.status == Status.SUCCESS
    assert res.margins["torque_limits"] > 15.0
    np.testing.assert_array_equal(res.x, unlimited.x)  # bit for bit: no second stage ran
    assert res.nit == unlimited.nit


def test_limits_just_below_the_plans_peaks_cost_little(ur5_problem, unlimited):
    """Every joint limited to 95 % of the unlimited plan's peak torque.

    From the cubic guess with the torque rows in, sqp ended "infeasible" (J 4085, 0.55 N m
    over at the shoulder); the plan needs only a small change, so the limited optimum is
    within 1 % of the unlimited one (measured +0.17 %), never below it.
    """
    peak = np.abs(unlimited.tau).max(axis=0)
    calls = []
    res = solve(
        replace(ur5_problem, torque_limits=np.maximum(0.95 * peak, 0.5)), callback=lambda *a: calls.append(a)
    )
    assert res.status == Status.SUCCESS, res.message
    assert res.margins["torque_limits"] >= -1e-6  # the dense check's worst value, in N m
    assert unlimited.cost <= res.cost <= 1.01 * unlimited.cost
    assert np.abs(res.tau[:, 1]).max() == pytest.approx(0.95 * peak[1], abs=1e-5)  # the shoulder's binds
    assert [c[0] for c in calls] == list(range(1, res.nit + 1))  # one count across both stages


def test_a_warm_start_is_not_staged(ur5_problem, unlimited):
    """x0 keeps the basin it was given: one solve from it with every row, as before."""
    peak = np.abs(unlimited.tau).max(axis=0)
    res = solve(replace(ur5_problem, torque_limits=np.maximum(0.95 * peak, 0.5)), x0=unlimited)
    assert res.status == Status.SUCCESS, res.message
    assert unlimited.cost <= res.cost <= 1.01 * unlimited.cost


def test_kinematic_limits_that_cannot_be_met_go_to_phase_1_at_once():
    """bravo7: 0.5 rad/s on three joints, one of them to move 1 rad in 2 s (a rest-to-rest move
    needs at least 0.5 rad/s on average, more with smooth accelerations). The kinematic stage
    ends "infeasible" and phase 1 names the constraints (158 iterations with the diagnosis's
    check of the torque bound alone; the solve from the cubic with every constraint, when it
    ran in between, took 169 on its own).
    """
    robot = robots.load("bravo7_no_ee")
    q0, qf = random_moves(robot, 2, seed=3)[1]
    res = solve(Problem(robot, q0, qf, tf=2.0))
    assert res.status == Status.INFEASIBLE
    assert "velocity_limits" in res.message and "cannot be met" in res.message
    assert res.margins["velocity_limits"] < -0.1  # [rad/s]: a real violation, not rounding
    assert res.nit < 200


def test_a_torque_bound_that_can_be_met_alone_is_not_blamed_alone():
    """ur5, seeded move: velocity and acceleration limits at 85 % of the plan's peaks and torque
    limits at 90 % of its sample peaks. Each set alone is met (the torque limits alone: J 263.3);
    together the solve ends "infeasible". The diagnosis used to say the torque limits "cannot be
    met even without the other constraints" (the least torque violation from the cubic is a local
    minimum); checked by the effort solve with that bound alone, it now says they cannot be met
    together.
    """
    robot = robots.load("ur5")
    q0, qf = random_moves(robot, 1, seed=5)[0]
    plan = solve(Problem(robot, q0, qf, tf=2.0))
    t = np.linspace(0.0, 2.0, 801)
    velocity, accel = (np.abs(plan.trajectory(t, order)).max(axis=0) for order in (1, 2))
    torque = np.maximum(0.9 * np.abs(plan.tau).max(axis=0), 0.5)
    alone = solve(Problem(robot, q0, qf, tf=2.0, torque_limits=torque))
    assert alone.status == Status.SUCCESS
    res = solve(Problem(robot, q0, qf, tf=2.0, velocity_limits=np.maximum(0.85 * velocity, 0.05),
                        accel_limits=np.maximum(0.85 * accel, 0.05), torque_limits=torque))  # fmt: skip
    assert res.status == Status.INFEASIBLE
    assert "cannot be met together" in res.message and "even without" not in res.message
