"""A prismatic joint's values are in [m] (rates [m/s], torques [N]): messages say so, on tiago's torso."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner import Problem
from planner.exceptions import InvalidInputError
from planner.model.result import Status
from planner.solvers.dispatch import initial_guess


@pytest.fixture(scope="module")
def tiago():
    return robots.load("tiago")


def test_the_robot_knows_which_joints_slide(tiago):
    assert tiago.joints[0] == "torso_lift_joint"
    assert tiago.prismatic.tolist() == [True] + [False] * (tiago.n - 1)
    assert not robots.load("ur5").prismatic.any()


def test_a_sliding_joint_s_violation_is_quoted_in_m_per_s(tiago):
    """0.12 m in 2 s is 0.06 m/s on average, within the torso's 0.07 m/s, but the cubic guess
    peaks at 1.5 x that, 0.09 m/s: 0.02 m/s over, in m/s (not rad/s)."""
    q0 = 0.5 * (tiago.lower + tiago.upper)
    q0[0] = 0.1
    qf = q0.copy()
    qf[0] += 0.12
    guess = initial_guess(Problem(tiago, q0, qf, tf=2.0))
    assert guess.status == Status.INITIAL_GUESS
    assert (
        "velocity_limits: |qd| exceeds the limit by up to 0.02 m/s at joint torso_lift_joint" in guess.message
    )


def test_a_boundary_speed_above_a_sliding_joint_s_limit_is_refused_in_m_per_s(tiago):
    q0 = 0.5 * (tiago.lower + tiago.upper)
    qd0 = np.zeros(tiago.n)
    qd0[0] = 0.1
    with pytest.raises(
        InvalidInputError, match=r"qd0\[0\] = 0.1 m/s for joint 'torso_lift_joint' exceeds its limit 0.07 m/s"
    ):
        Problem(tiago, q0, q0, tf=2.0, qd0=qd0)


def test_a_joint_limit_s_margin_never_mixes_m_and_rad(tiago):
    """tiago's torso (prismatic) and arm (revolute) limits: one margin each, each in its own unit.

    Only the torso moves (0.12 m in 2 s, the cubic guess peaking at 0.09 m/s against 0.07 m/s), so
    the revolute joints' velocity margin is their smallest limit and the torso's is -0.02 m/s.
    """
    q0 = 0.5 * (tiago.lower + tiago.upper)
    q0[0] = 0.1
    qf = q0.copy()
    qf[0] += 0.12
    problem = Problem(tiago, q0, qf, tf=2.0)
    guess = initial_guess(problem)
    m = guess.margins
    assert m["velocity_limits[prismatic]"] == pytest.approx(0.07 - 1.5 * 0.12 / 2.0, abs=1e-9)
    assert m["velocity_limits"] == pytest.approx(float(np.min(problem.velocity_limits[1:])), abs=1e-12)
    assert m["position_limits[prismatic]"] == pytest.approx(0.1, abs=1e-12)  # at the start, 0.1 m above 0
    lines = guess.summary().splitlines()
    assert any(
        line.split() == ["velocity_limits[prismatic]", "violated", "by", "0.02", "m/s"] for line in lines
    )
    assert any(
        line.split()[:2] == ["velocity_limits", "met"] and line.endswith("rad/s to spare") for line in lines
    )
    assert any(line.startswith("torque_limits[prismatic]") and line.endswith(" N to spare") for line in lines)
    assert not any(
        k.endswith("[prismatic]")
        for k in initial_guess(Problem(robots.load("ur5"), np.zeros(6), np.full(6, 0.1), tf=2.0)).margins
    )
