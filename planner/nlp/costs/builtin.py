"""Built-in cost terms (paper eq. 3): integrals of g along the motion and terminal costs f.

Each term is a small frozen dataclass with a ``weight``, a ``name`` (its key in
``Problem.costs`` and ``Result.cost_terms``) and a ``unit``; ``unweighted(nlp, smp)`` is
its value in that unit, ``unweighted_gradient`` its exact gradient with respect to the
decision vector (chained through the basis matrices and the RNEA derivatives), and
``value``/``gradient`` multiply both by the weight. Integrals use the NLP's composite
Simpson rule on the sample grid; with a free final time the quadrature length T also
depends on tf, which :func:`integral` adds.

``gauss_newton(nlp, smp)`` is a positive semi-definite model (nx, nx) of the weighted
term's Hessian for Newton-type solvers: 2 J_r^T J_r for the least-squares terms (effort,
jerk, accel, posture, terminal; exact for the last four at a fixed final time, where
their quantities are linear in x), the curvature of the smoothed |p| for energy, and
zero for time (linear) and for user callables (no model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from planner.nlp.program import NLP, Samples

ENERGY_SMOOTHING_W = 1e-2  # [W]: |p| is replaced by sqrt(p^2 + d^2) - d, d this


def integral(nlp: NLP, smp: Samples, f: np.ndarray, df: np.ndarray) -> tuple[float, np.ndarray]:
    """int_{t0}^{tf} f dt and its gradient, from the integrand f (N,) and its Jacobian df (N, nx)."""
    T = smp.duration
    value = float(T * nlp.weights @ f)
    grad = T * (nlp.weights @ df)
    if nlp.free_time:  # the integral's length T also depends on tf
        grad[-1] += nlp.weights @ f
    return value, grad


def squares_hessian(nlp: NLP, smp: Samples, value: np.ndarray, jac: np.ndarray, weights=None) -> np.ndarray:
    """2 J_r^T J_r (nx, nx) for the residuals r_ji = sqrt(T W_j w_i) value_ji (W: Simpson weights).

    ``value`` (N, n) and its Jacobian ``jac`` (N, n, nx); with a free final time r also
    depends on tf through sqrt(T), adding r / (2 T) to the last column.
    """
    T = smp.duration
    w = np.ones(value.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    root = np.sqrt(T * nlp.weights)[:, None] * np.sqrt(w)[None, :]
    jr = root[:, :, None] * jac
    if nlp.free_time:
        jr[:, :, -1] += (0.5 / T) * root * value
    R = jr.reshape(value.size, jac.shape[2])  # explicit rows: nx may be 0 (a cubic)
    return 2.0 * (R.T @ R)


class CostTerm:
    """A weighted term of the performance index; subclasses give ``_evaluate``."""

    name: str
    unit: str
    weight: float

    def _evaluate(self, nlp: NLP, smp: Samples, gradient: bool) -> tuple[float, np.ndarray | None]:
        raise NotImplementedError

    def unweighted(self, nlp: NLP, smp: Samples) -> float:
        """The term's value in its own ``unit``, without the weight."""
        return self._evaluate(nlp, smp, False)[0]

    def unweighted_gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """d unweighted / dx (nx,)."""
        return self._evaluate(nlp, smp, True)[1]

    def value(self, nlp: NLP, smp: Samples) -> float:
        """weight x unweighted value."""
        return self.weight * self.unweighted(nlp, smp)

    def gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """d value / dx (nx,)."""
        return self.weight * self.unweighted_gradient(nlp, smp)

    def gauss_newton(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """A positive semi-definite model (nx, nx) of d^2 value / dx^2 (module docstring)."""
        return self.weight * self._curvature(nlp, smp)

    def _curvature(self, nlp: NLP, smp: Samples) -> np.ndarray:
        return np.zeros((nlp.nx, nlp.nx))  # linear (time) or unknown (user callables)


@dataclass(frozen=True)
class Effort(CostTerm):
    """Control effort int sum_i w_i tau_i^2 dt [N^2 m^2 s] (paper eq. 17); ``joint_weights`` w_i."""

    joint_weights: np.ndarray
    weight: float = 1.0
    name: str = "effort"
    unit: str = "N^2 m^2 s"

    def _evaluate(self, nlp, smp, gradient):
        w = np.asarray(self.joint_weights, dtype=float)
        f = (smp.tau**2) @ w
        if not gradient:
            return nlp.integrate(f, smp.duration), None
        df = 2.0 * np.einsum("jr,jrx->jx", smp.tau * w, smp.dtau)
        return integral(nlp, smp, f, df)

    def _curvature(self, nlp, smp):
        return squares_hessian(nlp, smp, smp.tau, smp.dtau, self.joint_weights)


@dataclass(frozen=True)
class Energy(CostTerm):
    """Mechanical energy int sum_i |tau_i qd_i| dt [J], with |p| smoothed to sqrt(p^2 + d^2) - d.

    The absolute value has a kink at zero power, where SLSQP's gradients would jump;
    the smoothed form is differentiable everywhere, equals |p| - d + O(d^2/|p|) away
    from zero and under-estimates |p| by at most d per joint, so the smoothed integral
    is within n d T of the true one (d = ``smoothing`` [W], default 0.01 W).
    """

    weight: float = 1.0
    smoothing: float = ENERGY_SMOOTHING_W
    name: str = "energy"
    unit: str = "J"

    def _evaluate(self, nlp, smp, gradient):
        d = self.smoothing
        p = smp.tau * smp.qd
        root = np.sqrt(p**2 + d**2)
        f = (root - d).sum(axis=1)
        if not gradient:
            return nlp.integrate(f, smp.duration), None
        slope = p / root  # d|p|_smooth / dp
        dp = smp.qd[:, :, None] * smp.dtau + smp.tau[:, :, None] * smp.dqd
        return integral(nlp, smp, f, np.einsum("jr,jrx->jx", slope, dp))

    def _curvature(self, nlp, smp):
        """sum_j T W_j h_j dp_j^T dp_j with h = d^2 / (p^2 + d^2)^(3/2) >= 0, the smoothed |p|''."""
        d, p = self.smoothing, smp.tau * smp.qd
        h = d**2 / np.sqrt(p**2 + d**2) ** 3
        dp = smp.qd[:, :, None] * smp.dtau + smp.tau[:, :, None] * smp.dqd
        R = (np.sqrt(smp.duration * nlp.weights[:, None] * h)[:, :, None] * dp).reshape(p.size, nlp.nx)
        return R.T @ R


class _SquaredIntegral:
    """int sum_i v_i^2 dt of the sampled quantity ``quantity`` (qdd, qddd): value, gradient, Gauss-Newton."""

    quantity: ClassVar[str]

    def _evaluate(self, nlp, smp, gradient):
        v = smp.value(self.quantity)
        f = (v**2).sum(axis=1)
        if not gradient:
            return nlp.integrate(f, smp.duration), None
        return integral(nlp, smp, f, 2.0 * np.einsum("jr,jrx->jx", v, smp.jacobian(self.quantity)))

    def _curvature(self, nlp, smp):
        return squares_hessian(nlp, smp, smp.value(self.quantity), smp.jacobian(self.quantity))


@dataclass(frozen=True)
class Jerk(_SquaredIntegral, CostTerm):
    """Smoothness int sum_i qddd_i^2 dt [rad^2 s^-5]."""

    quantity: ClassVar[str] = "qddd"
    weight: float = 1.0
    name: str = "jerk"
    unit: str = "rad^2/s^5"


@dataclass(frozen=True)
class Acceleration(_SquaredIntegral, CostTerm):
    """Regulariser int sum_i qdd_i^2 dt [rad^2 s^-3].

    Effort alone is nearly indifferent to joints with almost no inertia (a wrist
    flange): a small weight makes such problems well posed without changing the
    motion of the heavy joints much.
    """

    quantity: ClassVar[str] = "qdd"
    weight: float = 1.0
    name: str = "accel"
    unit: str = "rad^2/s^3"


@dataclass(frozen=True)
class Duration(CostTerm):
    """Motion time J = tf - t0 [s]: alone, with torque limits, the minimum-time problem."""

    weight: float = 1.0
    name: str = "time"
    unit: str = "s"

    def _evaluate(self, nlp, smp, gradient):
        grad = np.zeros(nlp.nx)
        if nlp.free_time:
            grad[-1] = 1.0
        return float(smp.duration), grad


@dataclass(frozen=True)
class Posture(CostTerm):
    """Terminal cost |q(tf) - q_pref|^2 [rad^2] for a free final configuration (end-effector goal)."""

    weight: float
    preferred: np.ndarray
    name: str = "posture"
    unit: str = "rad^2"

    def _evaluate(self, nlp, smp, gradient):
        d = smp.q[-1] - self.preferred
        value = float(d @ d)
        return value, (2.0 * d @ smp.dq[-1] if gradient else None)

    def _curvature(self, nlp, smp):
        return 2.0 * smp.dq[-1].T @ smp.dq[-1]


@dataclass(frozen=True)
class Terminal(CostTerm):
    """Terminal cost f = |q(tf) - q_ref|^2 + |qd(tf) - qd_ref|^2 [rad^2 + rad^2/s^2] (paper eq. 3's f).

    The planner fixes qd(tf) = qdf, and q(tf) unless an end-effector goal frees it, so
    only a free final configuration moves this term; it is still reported.
    """

    weight: float
    q_ref: np.ndarray
    qd_ref: np.ndarray
    name: str = "terminal"
    unit: str = "rad^2"

    def _evaluate(self, nlp, smp, gradient):
        dq = smp.q[-1] - self.q_ref
        dv = smp.qd[-1] - self.qd_ref
        value = float(dq @ dq + dv @ dv)
        if not gradient:
            return value, None
        return value, 2.0 * (dq @ smp.dq[-1] + dv @ smp.dqd[-1])

    def _curvature(self, nlp, smp):
        return 2.0 * (smp.dq[-1].T @ smp.dq[-1] + smp.dqd[-1].T @ smp.dqd[-1])
