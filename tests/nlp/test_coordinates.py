"""Whitened coordinates x = W u of the decision vector (planner.nlp.coordinates)."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

import robots
from planner import Problem
from planner.model.paper import example1
from planner.nlp.coordinates import AMPLIFICATION_MAX, Whitening
from planner.nlp.program import NLP


@pytest.fixture(scope="module")
def free_time_nlp():
    ur5 = robots.load("ur5")
    q0, qf = [0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]
    return NLP(Problem(ur5, q0, qf, tf=2.0, terms=3, tf_range=(0.5, 4.0)))


def full_matrix(w: Whitening) -> np.ndarray:
    """W as one (nx, nx) matrix: Wz per joint on the diagonal, 1 for a free final time."""
    blocks = [w.Wz] * w.n + ([np.eye(1)] if w.free_time else [])
    return scipy.linalg.block_diag(*blocks)


def test_round_trip_and_the_final_time_column(free_time_nlp):
    nlp = free_time_nlp
    w = Whitening.of(nlp)
    x = nlp.initial_guess() + np.linspace(-0.3, 0.4, nlp.nx)
    np.testing.assert_allclose(w.x(w.u(x)), x, rtol=1e-10, atol=1e-12)
    assert w.u(x)[-1] == x[-1]  # the final time keeps its own column (its bounds stay bounds)
    np.testing.assert_allclose(w.x(x), full_matrix(w) @ x, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("grid", ["samples", "constraints"])
def test_jacobians_evaluated_in_u_are_the_chain_rule_s(free_time_nlp, grid):
    """evaluate(columns=Wz) applies Wz to the basis maps: J W of the Jacobians in x, to rounding."""
    nlp = free_time_nlp.with_extra_points(np.array([0.0137, 0.5123]))
    w = Whitening.of(nlp)
    x = nlp.initial_guess() + 0.01 * np.linspace(-1.0, 1.0, nlp.nx)
    smp = nlp.evaluate(x, grid=grid)
    moved = nlp.evaluate(x, grid=grid, columns=w.Wz)
    assert moved is not smp and nlp.evaluate(x, grid=grid, columns=w.Wz) is moved  # cached apart
    assert nlp.evaluate(x, derivatives=False, grid=grid) is moved  # the values are the same
    W = full_matrix(w)
    for name in ("dq", "dqd", "dqdd", "dqddd", "dtau"):
        raw = getattr(smp, name)
        np.testing.assert_allclose(getattr(moved, name), raw @ W, rtol=0, atol=1e-13 * np.abs(raw @ W).max())
        np.testing.assert_allclose(w.columns(raw), raw @ W, rtol=0, atol=1e-13 * np.abs(raw @ W).max())
    np.testing.assert_array_equal(moved.tau, smp.tau)  # values are not touched
    # A directional derivative in u matches finite differences of tau along W e_k.
    k = 3
    step = 1e-6
    fd = (nlp.evaluate(x + step * W[:, k], derivatives=False, grid=grid).tau - smp.tau) / step
    np.testing.assert_allclose(moved.dtau[:, :, k], fd, rtol=1e-4, atol=1e-4 * np.abs(fd).max())


@pytest.mark.parametrize("terms", [2, 5, 8])
def test_every_direction_moves_the_sampled_acceleration_alike(terms):
    # The point of the change of variables: in u, the Simpson-weighted acceleration basis
    # has orthogonal columns of one length (sigma_1), up to the amplification cap.
    problem = example1("unconstrained", terms=terms)
    nlp = NLP(problem)
    w = Whitening.of(nlp)
    A = np.sqrt(nlp.weights)[:, None] * nlp.free_variable_basis(2)
    sigma = np.linalg.svd(A, compute_uv=False)
    kept = sigma >= sigma[0] / AMPLIFICATION_MAX
    gram = (A @ w.Wz).T @ (A @ w.Wz) / sigma[0] ** 2
    # Rounding: the whitened columns carry eps x amplification of relative error.
    amplification = sigma[0] / sigma[kept].min()
    tol = 1e-14 * amplification**2 + 1e-12
    np.testing.assert_allclose(np.diag(gram)[kept], 1.0, atol=max(tol, 1e-9))
    # The raw basis is badly conditioned at K = 8 (the reason for all this), u is not.
    if terms == 8:
        assert sigma[0] / sigma[-1] > 1e10


def test_the_same_w_for_every_round_of_one_problem():
    problem = replace(example1("unconstrained"), terms=4)
    nlp = NLP(problem)
    child = nlp.with_extra_points(np.array([0.123, 0.456]))
    np.testing.assert_array_equal(Whitening.of(nlp).Wz, Whitening.of(child).Wz)
    np.testing.assert_array_equal(Whitening.of(nlp).Wz, Whitening.of(NLP(problem)).Wz)
