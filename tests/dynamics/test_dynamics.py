"""Inverse dynamics: Pinocchio RNEA on the generated two-link arm equals the paper's eqs. (15)-(16)."""

import numpy as np
import pytest

import robots
from planner.dynamics.inverse import inverse_dynamics, inverse_dynamics_derivatives, simpson_weights

M1 = M2 = 1.0
I1 = I2 = 0.1
D1 = 1.0
d1 = d2 = 0.5


def paper_torques(q, qd, qdd):
    """Equations (15)-(16) of the paper, vectorised over rows."""
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    # The paper prints d1 inside H11's bracket; the physically right term is the
    # distance of link 2's centre of mass, d2 (equal here since d1 = d2 = 0.5 m).
    H11 = M1 * d1**2 + I1 + M2 * (D1**2 + d2**2 + 2 * D1 * d2 * c2) + I2
    H22 = M2 * d2**2 + I2
    H12 = M2 * D1 * d2 * c2 + M2 * d2**2 + I2
    H = M2 * D1 * d2 * s2
    T1 = H11 * qdd[:, 0] + H12 * qdd[:, 1] - H * qd[:, 1] ** 2 - 2 * H * qd[:, 0] * qd[:, 1]
    T2 = H12 * qdd[:, 0] + H22 * qdd[:, 1] + H * qd[:, 0] ** 2
    return np.column_stack([T1, T2])


@pytest.fixture(scope="module")
def two_link():
    return robots.load("two-link")


def test_rnea_equals_paper_equations_15_16(two_link):
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-4, 4, size=(3, 200, 2))
    tau = inverse_dynamics(two_link, two_link.model.createData(), q, qd, qdd)
    # 1e-9: both are exact expressions of O(10) N m; only round-off differs.
    np.testing.assert_allclose(tau, paper_torques(q, qd, qdd), atol=1e-9, rtol=0)


def test_gravity_along_minus_z_gives_no_torque(two_link):
    q = np.random.default_rng(1).uniform(-3, 3, size=(10, 2))
    zeros = np.zeros_like(q)
    tau = inverse_dynamics(two_link, two_link.model.createData(), q, zeros, zeros)
    assert np.abs(tau).max() < 1e-12


@pytest.mark.parametrize("name", ["two-link", "ur5", "kinova"])
def test_rnea_derivatives_match_finite_differences(name):
    robot = robots.load(name)
    data = robot.model.createData()
    rng = np.random.default_rng(5)
    n = robot.n
    q, qd, qdd = rng.uniform(-1, 1, size=(3, 4, n))
    tau, dq, dv, mass = inverse_dynamics_derivatives(robot, data, q, qd, qdd)
    np.testing.assert_allclose(tau, inverse_dynamics(robot, data, q, qd, qdd), atol=1e-10)
    h = 1e-6
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        for arg, jac in ((0, dq), (1, dv), (2, mass)):
            plus = [q, qd, qdd]
            minus = [q, qd, qdd]
            plus[arg] = plus[arg] + e
            minus[arg] = minus[arg] - e
            numeric = (inverse_dynamics(robot, data, *plus) - inverse_dynamics(robot, data, *minus)) / (2 * h)
            # Central differences of smooth torques of O(100) N m: error ~ h^2 * 1e3 + 1e-14 / h.
            np.testing.assert_allclose(jac[:, :, k], numeric, atol=2e-6 * max(1.0, np.abs(numeric).max()))


def test_simpson_weights_integrate_cubics_exactly():
    w = simpson_weights(11)
    s = np.linspace(0, 1, 11)
    assert w @ (4 * s**3 + 3 * s**2) == pytest.approx(2.0, abs=1e-14)
    with pytest.raises(ValueError, match="odd"):
        simpson_weights(10)
