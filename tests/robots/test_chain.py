"""robots.chain: the planar chain of unit links, loaded as "chain-N"."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.exceptions import RobotLoadError
from robots.chain import chain_urdf


@pytest.mark.parametrize("n", [1, 3, 8])
def test_chain_loads_with_n_unlimited_joints(n):
    robot = robots.load(f"chain-{n}")
    assert robot.joints == tuple(f"joint{i}" for i in range(1, n + 1))
    assert robot.n == n
    assert np.all(np.isinf(robot.effort_limit)) and np.all(np.isinf(robot.velocity_limit))
    assert np.all(np.isinf(robot.lower)) and np.all(np.isinf(robot.upper))


def test_straight_chain_inertia_about_the_base_is_the_sum_of_rods():
    # Stretched out, link i's centre is i - 1/2 m from the base axis: parallel-axis theorem,
    # M[0, 0] = sum_i (1/12 + (i - 1/2)^2) exactly (1 kg, 1 m rods).
    n = 5
    model = pin.buildModelFromXML(chain_urdf(n))
    M = pin.crba(model, model.createData(), pin.neutral(model))
    expected = sum(1.0 / 12.0 + (i - 0.5) ** 2 for i in range(1, n + 1))
    assert M[0, 0] == pytest.approx(expected, rel=1e-12)
    # Gravity along -z, joints about z: no static torque in any posture.
    q = np.array([1.0, 0.0, 0.0, 1.0, 0.6, 0.8, 0.0, 1.0, -0.6, 0.8])  # cos/sin of 5 angles
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    assert np.abs(g).max() < 1e-12


def test_tip_frame_is_n_metres_out_when_straight():
    n = 4
    robot = robots.load(f"chain-{n}")
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    tip = data.oMf[model.getFrameId("tip")].translation
    np.testing.assert_allclose(tip, [n, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("bad", [0, -2, 2.5, True])
def test_chain_rejects_a_bad_length(bad):
    with pytest.raises(ValueError, match="whole number of links"):
        chain_urdf(bad)


def test_chain_zero_is_not_a_robot_name():
    with pytest.raises(RobotLoadError, match="chain-N"):
        robots.load("chain-0")
