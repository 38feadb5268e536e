"""planner.solvers.qp_subproblem: the working-set QP is the QP over every row, whatever the back-end."""

from __future__ import annotations

import numpy as np
import pytest

from planner.solvers.qp_subproblem import QP_BACKENDS, Point, Subproblem, violation


def random_point(seed: int, n: int = 12, m: int = 400) -> tuple[Point, np.ndarray]:
    """A point with m rows, some violated, and an ill-conditioned positive definite Hessian."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    U, _ = np.linalg.qr(A)
    H = U @ np.diag(np.logspace(-6, 2, n)) @ U.T  # condition 1e8, like a wrist
    J = rng.normal(size=(m, n))
    g = rng.uniform(-0.05, 2.0, size=m)  # a few rows violated at d = 0
    grad = rng.normal(size=n)
    p = Point(np.zeros(n), 0.0, g, np.zeros(0), violation(g, np.zeros(0)), grad, H, J, np.zeros((0, n)))
    return p, H


def kkt_residual(p: Point, H: np.ndarray, step) -> float:
    """|H d + grad - J_S^T lam| with lam >= 0 and complementary slackness, worst part."""
    d = step.d
    r = H @ d + p.grad - p.J[step.rows].T @ step.lam
    slack = p.g[step.rows] + p.J[step.rows] @ d + step.v
    return max(float(np.abs(r).max()), float(np.abs(step.lam * slack).max(initial=0.0)),
               float(-step.lam.min(initial=0.0)))  # fmt: skip


@pytest.mark.parametrize("backend", QP_BACKENDS)
@pytest.mark.parametrize("seed", [0, 1])
def test_working_set_solution_satisfies_every_row(backend, seed):
    p, H = random_point(seed)
    sub = Subproblem(backend)
    lo, hi = np.full(p.x.size, -np.inf), np.full(p.x.size, np.inf)
    step = sub.solve(p, H, 1e3, lo, hi)
    assert step.ok
    assert step.v <= 1e-9  # the linearisation is compatible: no elastic slack
    assert (p.g + p.J @ step.d).min() >= -1e-8  # every row, not only the working set
    assert step.rows.size < p.g.size / 4  # and the QP saw a small share of them
    assert kkt_residual(p, H, step) <= 1e-6


def test_backends_agree():
    p, H = random_point(3)
    lo, hi = np.full(p.x.size, -np.inf), np.full(p.x.size, np.inf)
    steps = [Subproblem(b).solve(p, H, 1e3, lo, hi) for b in QP_BACKENDS]
    for s in steps[1:]:
        np.testing.assert_allclose(s.d, steps[0].d, atol=1e-5 * max(1.0, np.abs(steps[0].d).max()))


def test_no_row_needed_is_the_newton_step():
    p, H = random_point(4)
    p.g[:] = 1e12  # nothing anywhere near its bound
    p.theta = 0.0
    lo, hi = np.full(p.x.size, -np.inf), np.full(p.x.size, np.inf)
    step = Subproblem("daqp").solve(p, H, 1e3, lo, hi)
    np.testing.assert_allclose(step.d, -np.linalg.solve(H, p.grad), rtol=1e-8)
    assert step.rows.size == 0
