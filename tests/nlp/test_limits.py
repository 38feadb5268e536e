"""Torque, velocity, acceleration and jerk limits on real robots: active, met, certified."""

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner import InvalidInputError, Problem, solve
from planner.model.obstacles import Sphere
from planner.nlp.assembly import problem_constraints
from planner.nlp.program import NLP
from tests.constraint_cases import (
    LIMIT_CASES,
    LIMIT_FIELDS,
    OBSTACLE_SPHERE,
    SAMPLES,
    TERMS,
    dense_times,
    fd_jacobian,
)

ACTIVE_SHARE = 0.999  # an active limit is reached: the optimum rides it (to solver accuracy, << 0.1 %)


def peaks(robot, result, order):
    """Largest |quantity| per joint on the 10x grid, computed from the closed form (and RNEA)."""
    t = dense_times(result)
    tr = result.trajectory
    if order is not None:
        return np.abs(tr(t, order)).max(axis=0)
    data = robot.model.createData()
    config = robot.configuration(tr(t))
    qd, qdd = tr(t, 1), tr(t, 2)
    tau = np.array([pin.rnea(robot.model, data, c, v, a) for c, v, a in zip(config, qd, qdd)])
    return np.abs(tau).max(axis=0)


@pytest.fixture(scope="module", params=list(LIMIT_CASES))
def limited(request):
    """(kind, robot, limit, unconstrained plan, constrained plan) for one limit kind."""
    kind = request.param
    name, q0, qf, kwargs = LIMIT_CASES[kind]
    field, order = LIMIT_FIELDS[kind]
    robot = robots.load(name)
    base = dict(terms=TERMS, samples=SAMPLES, **kwargs)
    free = solve(Problem(robot, q0, qf, **{field: False}, **base))
    assert free.success, free.message
    if kind == "velocity_limits":
        limit = robot.velocity_limit  # the URDF's, on by default
        constrained = solve(Problem(robot, q0, qf, **base))
    else:
        # 80 % of the unconstrained peak on the joints that move hard: surely active, yet feasible.
        peak = peaks(robot, free, order)
        limit = np.where(peak > 0.25 * peak.max(), 0.8 * peak, np.inf)
        constrained = solve(Problem(robot, q0, qf, **{field: limit}, **base))
    return kind, robot, limit, free, constrained


def test_unconstrained_plan_violates_the_limit(limited):
    kind, robot, limit, free, _ = limited
    order = LIMIT_FIELDS[kind][1]
    assert np.any(peaks(robot, free, order) > limit * (1 + 1e-3)), kind


def test_constrained_plan_meets_the_limit_on_the_dense_grid_and_it_is_active(limited):
    kind, robot, limit, _, res = limited
    assert res.success, res.message
    assert res.status == "success"
    order = LIMIT_FIELDS[kind][1]
    peak = peaks(robot, res, order)
    # Certified tolerance: 1e-6 in the quantity's unit on the 10x grid.
    assert np.all(peak <= limit + 1e-6), (kind, peak, limit)
    finite = np.isfinite(limit)
    assert np.max(peak[finite] / limit[finite]) >= ACTIVE_SHARE, (kind, peak, limit)
    assert res.margins[kind] >= -1e-6


def test_default_limits_come_from_the_urdf():
    robot = robots.load("ur5")
    p = Problem(robot, np.zeros(6), np.full(6, 0.1))
    np.testing.assert_array_equal(p.torque_limits, robot.effort_limit)
    np.testing.assert_array_equal(p.velocity_limits, robot.velocity_limit)
    assert np.all(np.isinf(p.accel_limits)) and np.all(np.isinf(p.jerk_limits))
    names = [c.name for c in problem_constraints(p)]
    assert names == ["position_limits", "velocity_limits", "torque_limits"]


def test_limits_overridden_and_disabled_per_joint():
    robot = robots.load("ur5")
    p = Problem(
        robot, np.zeros(6), np.full(6, 0.1), torque_limits=[10, np.inf, 10, 5, 5, 5], accel_limits=4.0
    )
    np.testing.assert_array_equal(p.torque_limits, [10, np.inf, 10, 5, 5, 5])
    np.testing.assert_array_equal(p.accel_limits, np.full(6, 4.0))
    tau = next(c for c in problem_constraints(p) if c.name == "torque_limits")
    assert tau.columns == 10  # 5 limited joints x 2 sides
    off = Problem(robot, np.zeros(6), np.full(6, 0.1), torque_limits=False, velocity_limits=None)
    assert [c.name for c in problem_constraints(off)] == ["position_limits"]


def test_two_link_arm_has_no_limits_so_example1_is_unchanged():
    p = Problem(robots.load("two-link"), np.deg2rad([0, 30]), np.deg2rad([120, 60]))
    assert problem_constraints(p) == []


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(torque_limits=[1, 2]), "torque_limits has 2 values"),
        (dict(velocity_limits=0.0), r"velocity_limits must be > 0 \(inf for no limit\)"),
        (dict(accel_limits=[np.nan] * 6), "accel_limits must be > 0"),
        (dict(jerk_limits="fast"), "jerk_limits must be True, False, a number"),
        (dict(qd0=[4.0, 0, 0, 0, 0, 0]), "qd0.*shoulder_pan_joint.*exceeds its limit 3.15"),
        (dict(qdd0=[0, 0, 9.0, 0, 0, 0], accel_limits=5.0), "qdd0.*elbow_joint.*exceeds its limit 5"),
    ],
)
def test_bad_limits_raise_invalid_input(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        Problem(robots.load("ur5"), np.zeros(6), np.full(6, 0.1), **kwargs)


def test_infeasible_torque_limit_is_named_with_its_excess():
    # One joint about a vertical axis: constant inertia I, no gravity. Any rest-to-rest move
    # of D rad in T s needs a peak torque of at least 4 I D / T^2 (bang-bang bound), so half
    # of that is infeasible by at least the difference, whatever the trajectory.
    robot = robots.load("ur5", joints=["shoulder_pan_joint"])
    inertia = pin.crba(robot.model, robot.model.createData(), np.zeros(1))[0, 0]
    distance, duration = 1.0, 0.5
    needed = 4 * inertia * distance / duration**2
    limit = 0.5 * needed
    p = Problem(
        robot, [0.0], [distance], tf=duration, samples=SAMPLES, torque_limits=limit, velocity_limits=False
    )
    res = solve(p)
    assert not res.success
    assert res.status == "infeasible"
    assert res.message.startswith("torque_limits: |tau| exceeds the limit by up to")
    assert "shoulder_pan_joint" in res.message
    excess = -res.margins["torque_limits"]
    assert excess >= needed - limit - 1e-6
    assert f"{excess:.3g} N m" in res.message


def test_dense_check_failure_is_never_success_and_refinement_certifies():
    # 25 samples (the fewest that resolve K = 2) cannot resolve an active velocity limit: without
    # refinement rounds the dense check must fail the plan (never "success"); doubling the
    # samples shrinks the violation (O(h^2)) but only the exchange rounds certify it.
    name, q0, qf, kwargs = LIMIT_CASES["velocity_limits"]
    robot = robots.load(name)
    p = Problem(robot, q0, qf, terms=TERMS, samples=25, **kwargs)
    coarse = solve(p, refine=0)
    assert coarse.status == "constraint_violated" and not coarse.success
    assert coarse.message.startswith("velocity_limits: |qd| exceeds the limit by up to")
    finer = solve(p, refine=0, resample=2)
    assert finer.status == "constraint_violated" and finer.extra["samples"] == 24 * 2**2 + 1
    assert -finer.margins["velocity_limits"] < 0.25 * -coarse.margins["velocity_limits"]
    certified = solve(p)  # the default refinement rounds
    assert certified.success, certified.message
    assert certified.margins["velocity_limits"] >= -1e-6
    t = dense_times(certified)
    assert np.all(np.abs(certified.trajectory(t, 1)) <= robot.velocity_limit + 1e-6)


def test_limit_jacobians_match_finite_differences():
    robot = robots.load("kinova")
    _, q0, qf, kwargs = LIMIT_CASES["velocity_limits"]
    p = Problem(robot, q0, qf, terms=TERMS, samples=25, accel_limits=3.0, jerk_limits=20.0, **kwargs)
    nlp = NLP(p)
    x = nlp.initial_guess() + 0.1 * np.random.default_rng(3).normal(size=nlp.nx)
    for c in problem_constraints(p):
        jac = c.jacobian(nlp.evaluate(x))
        numeric = fd_jacobian(lambda y, c=c: c.margins(nlp.evaluate(y, derivatives=False)), x)
        # Samples are smooth in x: central differences with h = 1e-6 are good to ~1e-7 relative.
        np.testing.assert_allclose(jac, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()), err_msg=c.name)


def test_affine_in_coefficients_means_the_jacobian_is_the_same_everywhere():
    # sqp builds such a constraint's Jacobian once at a fixed final time: kinematic bounds only.
    _, q0, qf, kwargs = LIMIT_CASES["torque_limits"]
    limits = dict(accel_limits=3.0, jerk_limits=20.0, obstacles=[Sphere(**OBSTACLE_SPHERE)])
    p = Problem(robots.load("ur5"), q0, qf, terms=TERMS, samples=25, **limits, **kwargs)
    nlp = NLP(p)
    rng = np.random.default_rng(4)
    x, y = (nlp.initial_guess() + 0.1 * rng.normal(size=nlp.nx) for _ in range(2))
    affine = {}
    for c in problem_constraints(p):
        jx, jy = c.jacobian(nlp.evaluate(x)), c.jacobian(nlp.evaluate(y))
        affine[c.name] = c.affine_in_coefficients
        assert np.allclose(jx, jy, rtol=1e-12, atol=1e-12 * np.abs(jx).max()) == affine[c.name], c.name
    kinematic = ["position_limits", "velocity_limits", "acceleration_limits", "jerk_limits"]
    assert affine == {**dict.fromkeys(kinematic, True), "torque_limits": False, "obstacles": False}
