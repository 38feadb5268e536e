"""Fifth-order polynomial plus Fourier series trajectory basis (paper eqs. 6-14).

Each joint trajectory is written on normalised time s = (t - t0) / T, T = tf - t0, as

    theta(s) = P(s) + sum_k a_k cos(k pi s) + b_k sin(k pi s),

where the quintic P is the Hermite interpolant that makes theta, dtheta/ds and
d2theta/ds2 take their boundary values at s = 0 and s = 1 for ANY Fourier
coefficients. The trajectory is therefore linear in the coefficient vector

    y = [q0, T qd0, T^2 qdd0, qf, T qdf, T^2 qddf, a_1..a_K, b_1..b_K]

and the matrices returned by :func:`basis_matrices` map y to samples exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

MAX_ORDER = 3  # position, velocity, acceleration, jerk: what the NLP samples
CHECK_ORDER = MAX_ORDER + 2  # the jerk's extrema are roots of its derivative, whose slope is one more


@lru_cache(maxsize=1)
def hermite_monomials() -> np.ndarray:
    """Monomial coefficients (6, 6) of the quintic Hermite basis on [0, 1].

    Column j holds the coefficients of the basis function that has unit value for
    boundary condition j (order j % 3 at s = j // 3) and zero for the other five.
    """
    conditions = np.zeros((6, 6))
    for row, (s, order) in enumerate([(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)]):
        for power in range(order, 6):
            factor = np.prod(np.arange(power - order + 1, power + 1)) if order else 1.0
            conditions[row, power] = factor * float(s) ** (power - order)
    return np.linalg.inv(conditions)


@lru_cache(maxsize=CHECK_ORDER + 1)
def _monomial_factors(order: int) -> tuple[np.ndarray, np.ndarray]:
    """(factors, powers) with d^order/ds^order s^p = factors[p] s^powers[p] (0 where p < order)."""
    factors = np.zeros(6)
    for p in range(order, 6):
        factors[p] = np.prod(np.arange(p - order + 1, p + 1)) if order else 1.0
    powers = np.maximum(np.arange(6) - order, 0)
    factors.setflags(write=False)
    powers.setflags(write=False)
    return factors, powers


def _monomial_derivatives(s: np.ndarray, order: int) -> np.ndarray:
    """d^order/ds^order of [1, s, ..., s^5] at each s, shape (N, 6)."""
    factors, powers = _monomial_factors(order)
    return factors[None, :] * s[:, None] ** powers[None, :]


def fourier_derivatives(
    s: np.ndarray, fourier_terms: int, order: int, trig: tuple[np.ndarray, np.ndarray] | None = None
) -> np.ndarray:
    """d^order/ds^order of [cos(k pi s)]_k and [sin(k pi s)]_k, shape (N, 2K).

    Each derivative is +-cos or +-sin of k pi s (a quarter-period phase shift, applied
    exactly); ``trig`` = (cos, sin) of the (N, K) phases, when the caller has them.
    """
    w = np.pi * np.arange(1, fourier_terms + 1)
    c, sn = _trig(s, w) if trig is None else trig
    scale = w**order
    cos_part, sin_part = [(c, sn), (-sn, c), (-c, -sn), (sn, -c)][order % 4]
    return np.hstack([cos_part * scale, sin_part * scale])


def _trig(s: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    phase = np.outer(s, w)
    return np.cos(phase), np.sin(phase)


@lru_cache(maxsize=64)
def _boundary_values(fourier_terms: int) -> np.ndarray:
    """Fourier values (6, 2K) at the boundaries, ordered like the boundary conditions."""
    ends = np.array([0.0, 1.0])
    out = np.vstack([fourier_derivatives(ends, fourier_terms, m)[e] for e in (0, 1) for m in (0, 1, 2)])
    out.setflags(write=False)
    return out


def basis_matrices(s: np.ndarray, fourier_terms: int, order: int) -> np.ndarray:
    """Matrix B (N, 6 + 2K) with d^order theta/ds^order (s) = B @ y.

    Args:
        s: normalised times in [0, 1], shape (N,).
        fourier_terms: number K of Fourier terms (K >= 0).
        order: derivative order 0..5 with respect to s (4 and 5 serve the exact extrema of the jerk).
    """
    if not 0 <= order <= CHECK_ORDER:
        raise ValueError(f"order must be 0..{CHECK_ORDER}, got {order}")
    s = np.atleast_1d(np.asarray(s, dtype=float))
    return _basis(s, fourier_terms, order, None)


def _basis(
    s: np.ndarray, fourier_terms: int, order: int, trig: tuple[np.ndarray, np.ndarray] | None
) -> np.ndarray:
    """basis_matrices' body, with the (cos, sin) of the phases if the caller has them."""
    hermite = _monomial_derivatives(s, order) @ hermite_monomials()  # (N, 6)
    if fourier_terms == 0:
        return hermite
    fourier = fourier_derivatives(s, fourier_terms, order, trig) - hermite @ _boundary_values(fourier_terms)
    return np.hstack([hermite, fourier])


def basis_stack(s: np.ndarray, fourier_terms: int, orders: int) -> list[np.ndarray]:
    """``[basis_matrices(s, fourier_terms, m) for m in range(orders)]``, the cos and sin computed once."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    w = np.pi * np.arange(1, fourier_terms + 1)
    trig = _trig(s, w) if fourier_terms else None
    return [_basis(s, fourier_terms, m, trig) for m in range(orders)]


@lru_cache(maxsize=32)
def uniform_basis_stack(points: int, fourier_terms: int, orders: int) -> tuple[np.ndarray, ...]:
    """:func:`basis_stack` on ``points`` equally spaced s in [0, 1], read-only and remembered.

    The sample and check grids of every NLP are such grids, and a solve builds a new NLP
    (each K of terms="auto", each start, each certification round): rebuilding the dense
    grid's matrices took 1.5 ms a solve on Example 1, about a tenth of a warm solve. A
    pure function of its arguments, so remembering it changes no number (32 entries of at
    most a few MB).
    """
    out = tuple(basis_stack(np.linspace(0.0, 1.0, points), fourier_terms, orders))
    for b in out:
        b.setflags(write=False)
    return out


@dataclass(frozen=True)
class Trajectory:
    """Closed-form joint trajectory: boundary states plus Fourier coefficients.

    Positions in [rad] (or [m] for prismatic joints), times in [s]. Arrays have one
    entry per planned joint; ``a`` and ``b`` are (n, K) Fourier amplitudes in [rad].
    """

    t0: float
    tf: float
    q0: np.ndarray
    qd0: np.ndarray
    qdd0: np.ndarray
    qf: np.ndarray
    qdf: np.ndarray
    qddf: np.ndarray
    a: np.ndarray
    b: np.ndarray
    _y: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        T = self.duration
        y = np.vstack(
            [
                self.q0,
                T * self.qd0,
                T**2 * self.qdd0,
                self.qf,
                T * self.qdf,
                T**2 * self.qddf,
                np.asarray(self.a).T.reshape(-1, len(self.q0)),
                np.asarray(self.b).T.reshape(-1, len(self.q0)),
            ]
        )
        object.__setattr__(self, "_y", y)

    @property
    def duration(self) -> float:
        """Motion time T = tf - t0 in [s]."""
        return float(self.tf - self.t0)

    @property
    def fourier_terms(self) -> int:
        """Number K of Fourier terms per joint."""
        return int(np.shape(self.a)[1])

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q0)

    def with_terms(self, terms: int) -> Trajectory:
        """The same motion with ``terms`` >= K Fourier terms per joint, the new ones 0."""
        pad = np.zeros((self.n, terms - self.fourier_terms))
        a, b = (np.hstack([np.reshape(c, (self.n, self.fourier_terms)), pad]) for c in (self.a, self.b))
        return replace(self, a=a, b=b)

    def coefficients(self) -> np.ndarray:
        """Coefficient matrix Y (6 + 2K, n) such that theta^(m)(s) = B_m @ Y / T^m."""
        return self._y.copy()

    def __call__(self, t: np.ndarray | float, order: int = 0) -> np.ndarray:
        """Evaluate the order-th time derivative at times t [s]; returns (N, n).

        Times outside [t0, tf] are clipped: the robot rests at the boundary state.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = np.clip((t - self.t0) / self.duration, 0.0, 1.0)
        return basis_matrices(s, self.fourier_terms, order) @ self._y / self.duration**order

    @staticmethod
    def cubic(
        t0: float,
        tf: float,
        q0: np.ndarray,
        qf: np.ndarray,
        qd0: np.ndarray,
        qdf: np.ndarray,
        fourier_terms: int,
    ) -> Trajectory:
        """The cubic polynomial through the boundary positions and velocities.

        A cubic is the quintic whose boundary accelerations are the cubic's own, so
        it is represented exactly with zero Fourier coefficients: the paper's
        initial guess.
        """
        T = tf - t0
        q0, qf, qd0, qdf = (np.asarray(v, dtype=float) for v in (q0, qf, qd0, qdf))
        # theta(s) = c0 + c1 s + c2 s^2 + c3 s^3 in normalised time
        c2 = 3 * (qf - q0) - 2 * T * qd0 - T * qdf
        c3 = -2 * (qf - q0) + T * qd0 + T * qdf
        qdd0 = 2 * c2 / T**2
        qddf = (2 * c2 + 6 * c3) / T**2
        zeros = np.zeros((len(q0), fourier_terms))
        return Trajectory(t0, tf, q0, qd0, qdd0, qf, qdf, qddf, zeros, zeros.copy())
