"""Cost terms: each maps the samples to a value, its gradient and a Gauss-Newton Hessian.

Every term is an integral or terminal function of the sampled trajectory, so it needs
nothing but a :class:`planner.nlp.Samples` and the quadrature of the NLP. Every term
but Duration (linear) is a weighted sum of squares r^T r of sampled quantities, so
``gauss_newton`` returns 2 J_r^T J_r (J_r = dr/dx): the exact Hessian but for the
second derivatives of the quantities themselves (none for accelerations and
postures at a fixed final time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.nlp.program import NLP, Samples


@dataclass(frozen=True)
class Effort:
    """Control effort J = int_{t0}^{tf} sum_i w_i tau_i(t)^2 dt [N^2 m^2 s] (paper eq. 17)."""

    weights: np.ndarray
    name: str = "effort"

    def value(self, nlp: NLP, smp: Samples) -> float:
        """J at the samples, by composite Simpson."""
        return nlp.integrate((smp.tau**2) @ self.weights, smp.duration)

    def gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """dJ/dx (nx,), exact: chain of RNEA derivatives and basis matrices."""
        T = smp.duration
        wtau = nlp.weights[:, None] * smp.tau * self.weights[None, :]  # (N, n)
        grad = 2.0 * T * np.einsum("jr,jrx->x", wtau, smp.dtau)
        if nlp.free_time:  # the integral's length T also depends on tf
            grad[-1] += nlp.weights @ ((smp.tau**2) @ self.weights)
        return grad

    def gauss_newton(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """2 J_r^T J_r (nx, nx) of the residuals r_ji = sqrt(T W_j w_i) tau_ji."""
        return _squares_hessian(nlp, smp.duration, smp.tau, smp.dtau, self.weights)


@dataclass(frozen=True)
class Acceleration:
    """Regulariser J = w int_{t0}^{tf} sum_i qdd_i(t)^2 dt [rad^2 s^-3].

    Effort alone is nearly indifferent to joints with almost no inertia (a wrist
    flange): a small weight makes such problems well posed without changing the
    motion of the heavy joints much.
    """

    weight: float
    name: str = "acceleration"

    def value(self, nlp: NLP, smp: Samples) -> float:
        """w times the integral of the squared accelerations, by composite Simpson."""
        return self.weight * nlp.integrate((smp.qdd**2).sum(axis=1), smp.duration)

    def gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """dJ/dx (nx,), exact from the basis matrices."""
        T = smp.duration
        wq = nlp.weights[:, None] * smp.qdd
        grad = 2.0 * self.weight * T * np.einsum("jr,jrx->x", wq, smp.dqdd)
        if nlp.free_time:
            grad[-1] += self.weight * nlp.weights @ (smp.qdd**2).sum(axis=1)
        return grad

    def gauss_newton(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """2 J_r^T J_r (nx, nx) of the residuals r_ji = sqrt(w T W_j) qdd_ji."""
        return _squares_hessian(nlp, smp.duration, smp.qdd, smp.dqdd, np.full(nlp.n, self.weight))


@dataclass(frozen=True)
class Duration:
    """Time penalty J = w (tf - t0) [s], for minimum time-effort trade-offs."""

    weight: float
    name: str = "duration"

    def value(self, nlp: NLP, smp: Samples) -> float:
        """w T."""
        return self.weight * smp.duration

    def gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """dJ/dx: w on the tf entry, zero elsewhere."""
        grad = np.zeros(nlp.nx)
        if nlp.free_time:
            grad[-1] = self.weight
        return grad

    def gauss_newton(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """Zero: the term is linear in tf."""
        return np.zeros((nlp.nx, nlp.nx))


@dataclass(frozen=True)
class Posture:
    """Terminal cost J = w |qf - q_pref|^2 [rad^2] (paper eq. 3's f) for a free final configuration.

    Keeps a redundant arm's final posture near a preferred one when an end-effector
    goal leaves it free. The final configuration is the last sample (s = 1).
    """

    weight: float
    preferred: np.ndarray
    name: str = "posture"

    def value(self, nlp: NLP, smp: Samples) -> float:
        """w times the squared distance of the final configuration to the preferred one."""
        d = smp.q[-1] - self.preferred
        return self.weight * float(d @ d)

    def gradient(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """dJ/dx (nx,), exact: only the free qf entries see it."""
        return 2.0 * self.weight * (smp.q[-1] - self.preferred) @ smp.dq[-1]

    def gauss_newton(self, nlp: NLP, smp: Samples) -> np.ndarray:
        """2 w dq_f^T dq_f (nx, nx): exact, qf is linear in x."""
        jac = smp.dq[-1]
        return 2.0 * self.weight * (jac.T @ jac)


def _squares_hessian(
    nlp: NLP, T: float, value: np.ndarray, jac: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """2 J_r^T J_r for r_ji = sqrt(T W_j w_i) value_ji, W the Simpson weights (all positive).

    With a free final time, r also depends on tf through sqrt(T): d r/d tf gains
    r / (2 T) on top of the value's own derivative (the last column of ``jac``).
    """
    root = np.sqrt(T * nlp.weights)[:, None] * np.sqrt(weights)[None, :]  # (N, n)
    jr = root[:, :, None] * jac
    if nlp.free_time:
        jr[:, :, -1] += (0.5 / T) * root * value
    R = jr.reshape(-1, jac.shape[2])
    return 2.0 * (R.T @ R)
