"""Plans on real example-robot-data arms with gravity: boundary conditions met, cheaper than the cubic."""

import numpy as np
import pytest

import robots
from planner import Problem, solve

MOTIONS = {
    "ur5": ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]),
    "panda": ([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8], [0.5, -0.2, 0.2, -1.6, 0.2, 1.8, 0.5]),
    "kinova": ([0.0, 2.9, 1.3, -2.0, 1.4, 0.0], [0.5, 3.1, 1.6, -1.5, 1.7, 0.5]),
}


@pytest.fixture(scope="module", params=list(MOTIONS))
def plan(request):
    robot = robots.load(request.param)
    q0, qf = MOTIONS[request.param]
    problem = Problem(robot, q0, qf, tf=2.0, terms=2, samples=51)
    return problem, solve(problem)


def test_plan_succeeds_below_the_cubic(plan):
    problem, res = plan
    assert np.linalg.norm(problem.robot.model.gravity.linear) == pytest.approx(9.81)
    assert res.success, res.message
    assert res.cost < res.initial_cost
    assert res.margins["position_limits"] >= -1e-6


def test_boundary_conditions_are_met(plan):
    problem, res = plan
    tr = res.trajectory
    # The quintic absorbs the boundary conditions exactly: only round-off remains.
    np.testing.assert_allclose(tr(tr.t0)[0], problem.q0, atol=1e-9)
    np.testing.assert_allclose(tr(tr.tf)[0], problem.qf, atol=1e-9)
    np.testing.assert_allclose(tr(tr.t0, 1)[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(tr(tr.tf, 1)[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(res.q[0], problem.q0, atol=1e-9)
    np.testing.assert_allclose(res.q[-1], problem.qf, atol=1e-9)


def test_reported_torques_are_rnea_of_the_reported_motion(plan):
    problem, res = plan
    import pinocchio as pin

    robot = problem.robot
    data = robot.model.createData()
    config = robot.configuration(res.q)
    tau = np.array([pin.rnea(robot.model, data, c, v, a) for c, v, a in zip(config, res.qd, res.qdd)])
    np.testing.assert_allclose(res.tau, tau, atol=1e-9)
