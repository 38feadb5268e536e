"""The worst value of every constraint between the dense-grid points, from the closed form.

A margin checked only on a grid can dip below zero between its points. The check grid
is therefore completed by each constraint's local worst instants:

- kinematic bounds (q, qd, qdd, qddd of order m): the extrema of the m-th derivative
  are the roots of the (m+1)-th, which is known in closed form; each sign change of
  it on the dense grid brackets one root, refined by bisection to machine precision;
- torque bounds and distances: around every dense-grid local minimum of a column that
  could be its worst (within a bound on what a smooth function can dip between two
  points), a golden-section search on the bracketing interval, vectorised over all
  candidates at once, finished by a parabola through the three best points.

The instants found join the dense grid (:func:`check_points`), so every margin the
certification reports is the worst value of the closed form to about 1e-9 relative,
not just the worst grid value: at an extremum a smooth margin's error is quadratic in
the error of its instant, which bisection makes 6e-8 of a grid step and golden section
7e-5 of two (then a parabola refines it).
"""

from __future__ import annotations

import numpy as np

from planner.model.basis import basis_matrices
from planner.nlp.path import PathConstraint
from planner.nlp.program import NLP, Samples

BISECTIONS = 24  # halvings of a grid step (6e-8 of it): the extremum value is then exact to rounding
GOLDEN_STEPS = 20  # bracket shrinks to 0.618^20 = 7e-5 of two grid steps, then a parabola
GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
DIP_SAFETY = 4.0  # candidates: local minima within 4x the largest possible dip of the grid minimum


def check_points(nlp: NLP, x: np.ndarray, constraints: list[PathConstraint], dense: Samples) -> np.ndarray:
    """Normalised times, off the dense grid, of each constraint column's local worst values at x."""
    found = [_kinematic_extrema(nlp, x, c, dense.s) for c in constraints if c.kinematic_order is not None]
    searched = [c for c in constraints if c.kinematic_order is None]
    found += [_searched_minima(nlp, x, c, dense) for c in searched]
    if not found:
        return np.empty(0)
    points = np.unique(np.concatenate(found))
    return np.setdiff1d(points, dense.s)


def _kinematic_extrema(nlp: NLP, x: np.ndarray, c: PathConstraint, s: np.ndarray) -> np.ndarray:
    """Roots in (0, 1) of the derivative one order above ``c``'s quantity, for its bounded joints."""
    joints = c.bounded_joints()
    if joints.size == 0:
        return np.empty(0)
    order = c.kinematic_order + 1
    Y = nlp.trajectory(x).coefficients()[:, joints]  # (6 + 2K, J); the 1/T^m scale keeps signs
    K = nlp.fourier_terms
    if s is nlp.dense_grid:  # the check grid's matrices are shared by every NLP of the problem
        bases = nlp.uniform_basis("dense")
        d, slope = bases[order] @ Y, bases[order + 1] @ Y
    else:
        d, slope = basis_matrices(s, K, order) @ Y, basis_matrices(s, K, order + 1) @ Y
    # Where the derivative is zero at a grid point (a boundary velocity at rest), its sign on
    # either side is its slope's (``slope``): a root just after a resting start is not missed.
    zero = np.abs(d) <= 1e-12 * np.maximum(np.abs(d).max(axis=0), 1e-300)[None, :]
    after, before = np.where(zero, slope, d), np.where(zero, -slope, d)
    rows, cols = np.nonzero(after[:-1] * before[1:] < 0.0)  # one root in each bracket (s_r, s_r+1)
    if rows.size == 0:
        return np.empty(0)
    lo, hi, f_lo = s[rows].copy(), s[rows + 1].copy(), after[rows, cols]
    Yc = Y[:, cols]  # (6 + 2K, M): each bracket's own joint
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        f_mid = np.einsum("mk,km->m", basis_matrices(mid, K, order), Yc)
        same = np.sign(f_mid) == np.sign(f_lo)
        lo, f_lo = np.where(same, mid, lo), np.where(same, f_mid, f_lo)
        hi = np.where(same, hi, mid)
    return 0.5 * (lo + hi)


def _candidates(m: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the grid's local minima that could hide the constraint's worst value or a violation.

    Between two grid points a smooth margin can fall below the lower of them by at most
    about h^2 max|f''| / 8, i.e. an eighth of its largest second difference; minima within
    DIP_SAFETY times that of the whole matrix's minimum (or of -tolerance, when that is
    higher) are searched. A column whose grid values stay further above can be neither
    the worst nor violated, so it is not searched (a torque column far from its limit).
    """
    pad = np.full((1, m.shape[1]), np.inf)
    padded = np.vstack([pad, m, pad])
    local = (m <= padded[:-2]) & (m <= padded[2:])
    dip = np.abs(np.diff(m, 2, axis=0)).max(axis=0) / 8.0 if m.shape[0] > 2 else np.zeros(m.shape[1])
    reach = DIP_SAFETY * dip + 1e-12
    level = max(float(m.min()), -tolerance)
    return np.nonzero(local & (m <= level + reach[None, :]))


def _searched_minima(nlp: NLP, x: np.ndarray, c: PathConstraint, dense: Samples) -> np.ndarray:
    """Golden-section minima of ``c``'s columns around their dense-grid candidates."""
    m = c.margin_matrix(dense)
    if m.size == 0 or m.shape[0] < 2:
        return np.empty(0)
    rows, cols = _candidates(m, c.tolerance)
    if rows.size == 0:
        return np.empty(0)
    s = dense.s
    a, b = s[np.maximum(rows - 1, 0)], s[np.minimum(rows + 1, s.size - 1)]
    picks = np.arange(rows.size)

    def margin(t: np.ndarray) -> np.ndarray:
        return c.margin_matrix(nlp.evaluate_at(x, t, c.needs_dynamics, orders=1))[picks, cols]

    u, v = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    f_u, f_v = margin(u), margin(v)
    for _ in range(GOLDEN_STEPS):
        left = f_u < f_v  # the minimum lies in [a, v]: v <- u, new u; else in [u, b]: u <- v, new v
        a, b = np.where(left, a, u), np.where(left, v, b)
        new = np.where(left, b - GOLDEN * (b - a), a + GOLDEN * (b - a))
        f_new = margin(new)
        u, v, f_u, f_v = (
            np.where(left, new, v), np.where(left, u, new),
            np.where(left, f_new, f_v), np.where(left, f_u, f_new),
        )  # fmt: skip
    best = np.where(f_u < f_v, u, v)
    return np.concatenate([best, _parabola(u, v, f_u, f_v, a, b, margin)])


def _parabola(u, v, f_u, f_v, a, b, margin) -> np.ndarray:
    """The vertex of the parabola through (u, f_u), (v, f_v) and the bracket's midpoint, kept inside."""
    w = 0.5 * (a + b)
    f_w = margin(w)
    num = (w - u) ** 2 * (f_w - f_v) - (w - v) ** 2 * (f_w - f_u)
    den = (w - u) * (f_w - f_v) - (w - v) * (f_w - f_u)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = w - 0.5 * num / den
    inside = np.isfinite(vertex) & (vertex >= a) & (vertex <= b)
    return np.concatenate([w, vertex[inside]])
