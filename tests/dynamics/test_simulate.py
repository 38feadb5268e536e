"""Forward simulation with Pinocchio ABA: reproduces the plan under its own RNEA torques."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner.dynamics.simplified import SimplifiedDynamics
from planner.dynamics.simulate import PlanEvaluator, simulate, time_average
from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory

DEG = np.pi / 180


def example1_cubic(terms: int = 2) -> Trajectory:
    """Paper Example 1/2: (0, 30) deg to (120, 60) deg at rest, tf = 1 s, cubic polynomial."""
    return Trajectory.cubic(
        0.0, 1.0, np.array([0.0, 30.0]) * DEG, np.array([120.0, 60.0]) * DEG, np.zeros(2), np.zeros(2), terms
    )


@pytest.fixture(scope="module")
def two_link():
    return robots.load("two-link")


def test_plan_evaluator_matches_the_closed_form():
    rng = np.random.default_rng(0)
    n, K = 3, 2
    traj = Trajectory(0.2, 1.7, *rng.normal(size=(6, n)), rng.normal(size=(n, K)), rng.normal(size=(n, K)))
    plan = PlanEvaluator(traj)
    for t in np.linspace(0.2, 1.7, 7):
        for order, value in enumerate(plan(t)):
            # Same closed form folded differently: agreement to ~1e-13 (values of order 10).
            np.testing.assert_allclose(value, traj(t, order)[0], rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    ("method", "rtol", "steps"),
    [("DOP853", 1e-10, 1000), ("RK45", 1e-10, 1000), ("rk4", 1e-10, 1000)],
)
def test_full_model_torques_reproduce_the_plan(two_link, method, rtol, steps):
    traj = example1_cubic()
    sim = simulate(
        two_link, traj, SimplifiedDynamics(two_link), method=method, rtol=rtol, atol=1e-12, rk4_steps=steps
    )
    assert sim.success, sim.message
    # Torques are the full model's own (RNEA) along the plan, so ABA returns exactly the
    # planned acceleration: the only error is integration error. Adaptive methods keep
    # the local error near rtol * |state| ~ 1e-10 rad; RK4 with h = 1 ms has global
    # error ~h^4 |q^(5)| ~ 1e-11 rad (observed <= 1e-11). 1e-8 rad bounds both with
    # margin and is 1e7 below the open-loop errors of the simplified models (~0.1 rad).
    assert np.max(np.abs(sim.error)) < 1e-8
    assert np.max(np.abs(sim.rate_error)) < 1e-7
    np.testing.assert_allclose(sim.q[0], traj(0.0)[0], rtol=0, atol=0)


def test_full_model_torques_reproduce_a_ur5_plan():
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -60.0, 90.0, -120.0, -90.0, 0.0]) * DEG
    qf = q0 + np.array([20.0, -20.0, 20.0, 10.0, 10.0, 10.0]) * DEG
    traj = Trajectory.cubic(0.0, 1.0, q0, qf, np.zeros(6), np.zeros(6), 2)
    sim = simulate(ur5, traj, SimplifiedDynamics(ur5), rtol=1e-10, atol=1e-12, samples=51)
    assert sim.success, sim.message
    # As above: integration error only, here with gravity and six coupled joints.
    assert np.max(np.abs(sim.error)) < 1e-8


def test_open_loop_errors_grow_with_the_neglected_effects(two_link):
    traj = example1_cubic()
    no_coriolis = simulate(two_link, traj, SimplifiedDynamics(two_link, "coriolis"))
    no_velocity = simulate(two_link, traj, SimplifiedDynamics(two_link, "coriolis,centrifugal"))
    assert no_coriolis.success and no_velocity.success
    # Integration error is ~1e-9 rad at the default tolerances; errors of a degree or
    # more (0.017 rad) are the neglected dynamics, as in the paper's Figure 8.
    assert np.all(np.abs(no_coriolis.final_error) > 1 * DEG)
    assert np.all(np.abs(no_velocity.final_error) > np.abs(no_coriolis.final_error))
    assert np.all(no_velocity.rms_error > no_coriolis.rms_error)
    assert no_coriolis.label == "actual (neglecting coriolis)"


def test_rk4_and_adaptive_agree_on_an_open_loop_error(two_link):
    traj = example1_cubic()
    model = SimplifiedDynamics(two_link, "coriolis")
    adaptive = simulate(two_link, traj, model, rtol=1e-11, atol=1e-13)
    fixed = simulate(two_link, traj, model, method="rk4", rk4_steps=2000)
    # Two independent integrators; RK4 at h = 0.5 ms is accurate to ~1e-12 rad here.
    np.testing.assert_allclose(fixed.q, adaptive.q, rtol=0, atol=1e-9)


def test_a_torque_function_can_drive_the_model(two_link):
    traj = example1_cubic()
    rest = simulate(two_link, traj, lambda t: np.zeros(2), samples=11, label="no torque")
    # Zero torque from rest with gravity perpendicular to the plane: the arm stays put.
    np.testing.assert_allclose(rest.q, np.tile(traj(0.0)[0], (11, 1)), rtol=0, atol=1e-12)
    assert rest.label == "no torque"


def test_bad_options_raise(two_link):
    traj = example1_cubic()
    model = SimplifiedDynamics(two_link)
    with pytest.raises(InvalidInputError, match="unknown integrator 'euler'; allowed: DOP853"):
        simulate(two_link, traj, model, method="euler")
    with pytest.raises(InvalidInputError, match="rtol must be a positive number"):
        simulate(two_link, traj, model, rtol=-1.0)
    with pytest.raises(InvalidInputError, match="samples must be a whole number >= 2"):
        simulate(two_link, traj, model, samples=1)
    with pytest.raises(InvalidInputError, match="torque must be"):
        simulate(two_link, traj, "coriolis")
    with pytest.raises(InvalidInputError, match="simplified model has 6 joints; robot 'two-link' has 2"):
        simulate(two_link, traj, SimplifiedDynamics(robots.load("ur5")))


def test_time_average_simpson_and_trapezoid():
    # Simpson is exact for cubics; the trapezoid rule's error for t^2 on [0, 2] with
    # 9 intervals is h^2 (b - a) f'' / 12 / (b - a) = (2/9)^2 / 6 exactly.
    odd = np.linspace(0.0, 2.0, 11)
    assert time_average(odd, odd**3) == pytest.approx(2.0, rel=1e-14)
    even = np.linspace(0.0, 2.0, 10)
    assert time_average(even, even**2) == pytest.approx(4.0 / 3.0 + (2.0 / 9.0) ** 2 / 6.0, rel=1e-12)
