"""Basis: boundary conditions for any coefficients, exact derivatives, the cubic guess."""

import numpy as np
import pytest

from planner.model.basis import Trajectory, basis_matrices


def random_trajectory(rng: np.random.Generator, n: int = 3, terms: int = 4) -> Trajectory:
    t0, T = rng.uniform(-1, 1), rng.uniform(0.3, 3.0)
    q0, qd0, qdd0, qf, qdf, qddf = rng.normal(size=(6, n))
    a, b = rng.normal(size=(2, n, terms))
    return Trajectory(t0, t0 + T, q0, qd0, qdd0, qf, qdf, qddf, a, b)


@pytest.mark.parametrize("seed", range(5))
def test_six_boundary_conditions_hold_for_random_coefficients(seed):
    tr = random_trajectory(np.random.default_rng(seed))
    # 1e-10: the conditions hold by construction; only round-off of O(1) numbers remains.
    for t, values in ((tr.t0, (tr.q0, tr.qd0, tr.qdd0)), (tr.tf, (tr.qf, tr.qdf, tr.qddf))):
        for order, expected in enumerate(values):
            np.testing.assert_allclose(tr(t, order)[0], expected, atol=1e-10, rtol=0)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_equal_numerical_derivatives(order):
    tr = random_trajectory(np.random.default_rng(42))
    t = np.linspace(tr.t0 + 0.05, tr.tf - 0.05, 13)
    h = 1e-5
    numeric = (tr(t + h, order - 1) - tr(t - h, order - 1)) / (2 * h)
    # Central differences: error ~ h^2 * |4th derivative| ~ 1e-10 * O(1e3) for K = 4 terms.
    np.testing.assert_allclose(tr(t, order), numeric, atol=1e-5 * max(1, np.abs(numeric).max()))


def test_basis_is_linear_in_coefficients_and_matches_trajectory():
    rng = np.random.default_rng(7)
    tr = random_trajectory(rng, n=2, terms=3)
    s = rng.uniform(0, 1, 9)
    t = tr.t0 + s * tr.duration
    for order in range(4):
        B = basis_matrices(s, tr.fourier_terms, order)
        assert B.shape == (9, 6 + 2 * tr.fourier_terms)
        np.testing.assert_allclose(B @ tr.coefficients() / tr.duration**order, tr(t, order), atol=1e-9)


def test_cubic_is_represented_exactly():
    q0, qf = np.array([0.0, 0.5]), np.array([2.0, 1.0])
    qd0, qdf = np.array([0.3, 0.0]), np.array([-0.2, 0.1])
    tr = Trajectory.cubic(0.0, 2.0, q0, qf, qd0, qdf, fourier_terms=2)
    s = np.linspace(0, 1, 11)
    T = 2.0
    c2 = 3 * (qf - q0) - 2 * T * qd0 - T * qdf
    c3 = -2 * (qf - q0) + T * qd0 + T * qdf
    expected = q0 + np.outer(s, T * qd0) + np.outer(s**2, c2) + np.outer(s**3, c3)
    np.testing.assert_allclose(tr(s * T), expected, atol=1e-12)
    assert np.all(tr.a == 0) and np.all(tr.b == 0)


def test_zero_terms_is_the_quintic():
    tr = Trajectory(0, 1, np.zeros(1), np.zeros(1), np.zeros(1), np.ones(1), np.zeros(1), np.zeros(1),
                    np.zeros((1, 0)), np.zeros((1, 0)))  # fmt: skip
    s = np.linspace(0, 1, 7)
    np.testing.assert_allclose(tr(s)[:, 0], 10 * s**3 - 15 * s**4 + 6 * s**5, atol=1e-12)


def test_times_outside_the_motion_are_clipped_to_rest():
    tr = random_trajectory(np.random.default_rng(3))
    np.testing.assert_allclose(tr(tr.t0 - 1.0)[0], tr.q0, atol=1e-10)
    np.testing.assert_allclose(tr(tr.tf + 5.0)[0], tr.qf, atol=1e-10)
