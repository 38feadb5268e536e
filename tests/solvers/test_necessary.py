"""Limits no trajectory can keep (planner.solvers.necessary): named before any search, on real robots."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import robots
from planner import Problem, solve
from planner.model.result import Status
from planner.model.targets import ViaPoint
from planner.solvers.necessary import acceleration_limited, farthest, leaves_bounds, speed_limited

TORSO_RISE_M = 0.2  # tiago's torso_lift_joint (prismatic, 0.07 m/s in its URDF) rises this much


@pytest.fixture(scope="module")
def tiago():
    return robots.load("tiago")


def torso_move(robot, tf: float) -> Problem:
    q0 = 0.5 * (robot.lower + robot.upper)
    torso = robot.joints.index("torso_lift_joint")
    q0[torso] = 0.1
    qf = q0.copy()
    qf[torso] += TORSO_RISE_M
    return Problem(robot, q0, qf, tf=tf)


def test_a_joint_slower_than_its_average_speed_is_named_with_the_final_time_that_could(tiago):
    """0.2 m in 2 s is 0.1 m/s on average, above the torso's 0.07 m/s: infeasible, no iteration
    run, the torso named (in m and m/s: it is prismatic) with 0.2 / 0.07 = 2.857 s. Before this
    check, tiago_dual's like move stopped after 12 iterations and blamed a head joint."""
    res = solve(torso_move(tiago, 2.0))
    assert res.status == Status.INFEASIBLE
    assert res.nit == 0
    assert res.message == (
        "velocity_limits: joint torso_lift_joint must move 0.2 m from the start to the end in 2 s "
        "(0.1 m/s on average), above its limit of 0.07 m/s: no trajectory can; a final time of at "
        "least 2.86 s could"
    )


def test_the_final_time_it_names_passes_the_check(tiago):
    """At tf = 0.2 / 0.07 s (plus 1e-9) the average speed is within the limit: nothing to report;
    the free final time reaching that far is not reported either."""
    assert speed_limited(torso_move(tiago, TORSO_RISE_M / 0.07 + 1e-9)) is None
    assert speed_limited(replace(torso_move(tiago, 2.0), tf_range=(1.0, 3.0))) is None
    assert "in 2.5 s" in speed_limited(replace(torso_move(tiago, 2.0), tf_range=(1.0, 2.5)))


def test_a_via_point_too_far_for_its_time_is_named():
    """ur5: 0.5 rad in the first 0.1 s is 5 rad/s on average, its URDF allows 3.15 rad/s."""
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -1.4, -1.5, 0.0])
    via = q0.copy()
    via[0] += 0.5
    res = solve(Problem(ur5, q0, q0 + 0.1, tf=2.0, via_points=[ViaPoint(0.1, via)]))
    assert res.status == Status.INFEASIBLE and res.nit == 0
    assert res.message.startswith(
        f"velocity_limits: joint {ur5.joints[0]} must move 0.5 rad from the start to the via point "
        "at t = 0.1 s in 0.1 s (5 rad/s on average), above its limit of 3.15 rad/s"
    )


@pytest.mark.parametrize(("v0", "vf"), [(0.0, 0.0), (0.4, -0.2), (-0.3, 0.5), (1.0, 1.0)])
def test_farthest_is_the_bang_bang_motion(v0, vf):
    """The displacement of full acceleration A until t1 then full braking, integrated in closed
    form, and its end speed vf; at rest at both ends it is A T^2 / 4."""
    T, A = 1.5, 2.0
    t1 = (vf - v0 + A * T) / (2 * A)
    peak = v0 + A * t1
    assert peak - A * (T - t1) == pytest.approx(vf, abs=1e-14)
    exact = v0 * t1 + A * t1**2 / 2 + peak * (T - t1) - A * (T - t1) ** 2 / 2
    assert farthest(v0, vf, T, A) == pytest.approx(exact, rel=1e-14)
    assert farthest(0.0, 0.0, T, A) == pytest.approx(A * T**2 / 4, rel=1e-15)


def test_a_move_beyond_full_acceleration_then_braking_is_named():
    """ur5, |qdd| <= 1 rad/s^2 for 2 s from rest to rest covers at most 1 rad: 1.01 rad cannot,
    0.99 rad is left to the solver, which meets the limit on the dense check."""
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -1.4, -1.5, 0.0])
    far, near = q0.copy(), q0.copy()
    far[0] += 1.01
    near[0] += 0.99
    res = solve(Problem(ur5, q0, far, tf=2.0, accel_limits=1.0))
    assert res.status == Status.INFEASIBLE and res.nit == 0
    assert res.message.startswith(
        f"acceleration_limits: joint {ur5.joints[0]} must move 1.01 rad in 2 s, farther than the 1 rad"
    )
    assert acceleration_limited(Problem(ur5, q0, near, tf=2.0, accel_limits=1.0)) is None


def test_a_speed_change_beyond_the_acceleration_limit_is_named():
    """From 0.5 to -0.5 rad/s in 2 s needs 0.5 rad/s^2 on average: a 0.4 rad/s^2 limit cannot."""
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -1.4, -1.5, 0.0])
    qd0, qdf = np.zeros(6), np.zeros(6)
    qd0[0], qdf[0] = 0.5, -0.5
    problem = Problem(ur5, q0, q0, tf=2.0, qd0=qd0, qdf=qdf, accel_limits=0.4)
    assert acceleration_limited(problem) == (
        f"acceleration_limits: joint {ur5.joints[0]} must change speed by 1 rad/s in 2 s, more than "
        "its limit of 0.4 rad/s^2 allows: no trajectory can"
    )


def test_a_boundary_velocity_out_of_the_state_box_is_named_at_once():
    """The box spans q0 to qf: panda's joint 1 ending on its lower side (qf < q0) with qdf > 0
    arrives from below the box, and starting on its upper side with qd0 > 0 leaves it. (z1's
    like move took 754 iterations, 21.6 s, to be found infeasible by the search.)"""
    panda = robots.load("panda")
    q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
    qf = q0 - 0.3
    qdf = np.zeros(7)
    qdf[1] = 0.2
    res = solve(Problem(panda, q0, qf, tf=2.0, qdf=qdf, state_box=True))
    assert res.status == Status.INFEASIBLE and res.nit == 0
    assert res.message == (
        f"state_box: joint {panda.joints[1]} ends on the box's lower bound -0.8 rad with qdf = 0.2 rad/s, "
        "arriving from outside the bound: every trajectory leaves it"
    )
    assert leaves_bounds(Problem(panda, q0, qf, tf=2.0, qd0=qdf, state_box=True), "state_box").startswith(
        f"state_box: joint {panda.joints[1]} starts on the box's upper bound -0.5 rad with qd0 = 0.2 rad/s"
    )
    # Into the box: nothing to report.
    assert leaves_bounds(Problem(panda, q0, qf, tf=2.0, qdf=-qdf, state_box=True), "state_box") is None


def test_a_start_on_a_position_limit_moving_out_is_named():
    """ur5's elbow starting exactly on its URDF upper limit with qd0 > 0."""
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -1.4, -1.5, 0.0])
    q0[2] = ur5.upper[2]
    qd0 = np.zeros(6)
    qd0[2] = 0.1
    assert leaves_bounds(Problem(ur5, q0, q0 - 0.2, tf=2.0, qd0=qd0), "position_limits") == (
        f"position_limits: joint {ur5.joints[2]} starts on its upper bound {ur5.upper[2]:.3g} rad with "
        "qd0 = 0.1 rad/s, moving out of the bound: every trajectory leaves it"
    )
