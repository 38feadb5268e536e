"""Whitened coordinates u of the decision vector, x = W u, for Newton-type solvers.

The paper's basis is nearly redundant: cos(k pi s) and sin(k pi s) on s in [0, 1] are
each complete on their own, so with both (and the quintic subtracted) some combinations
of coefficients barely move the motion. At K = 4..8 the sampled acceleration basis
has singular values from 1 down to about 1e-12 of the largest: the optimum sits at
coefficients of order 1e5 that nearly cancel, the Gauss-Newton matrix J^T J loses those
directions to rounding (its eigenvalues span 1e-24), and a Newton-type method crawls
along them for tens of iterations.

In u, one joint's free variables are z_i = Wz v_i, Wz = V diag(sigma_1 / sigma_j) from the
SVD of that joint's acceleration basis on the samples (Simpson-weighted), so every direction of
v changes the sampled acceleration by the same amount: the acceleration integral's
Gauss-Newton matrix is sigma_1^2 times the identity and the effort's is about as well
conditioned as the mass matrix. The final time (if free) keeps its own column. The
Jacobians are evaluated in u (``NLP.evaluate(..., columns=Wz)``: Wz applied to the basis
maps they are built from) BEFORE the Gauss-Newton products are formed, which keeps those
positive semi-definite (forming J^T J in x and transforming it after loses definiteness to
rounding).

The amplification sigma_1 / sigma_j is capped at AMPLIFICATION_MAX: a column of W of
norm A carries A x 1e-16 relative rounding, so 1e8 keeps the transformed Jacobians
good to about 1e-8.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.nlp.program import NLP

AMPLIFICATION_MAX = 1e8


@dataclass(frozen=True)
class Whitening:
    """x = W u with W block-diagonal: ``Wz`` (nz, nz) per joint, 1 for a free final time."""

    Wz: np.ndarray
    Wz_inv: np.ndarray
    n: int
    free_time: bool
    _last: dict = field(default_factory=dict, repr=False, compare=False)  # the last u() call

    @classmethod
    def of(cls, nlp: NLP) -> Whitening:
        """The whitening of ``nlp``'s free variables (module docstring), from its sample grid.

        Depends only on the problem's samples, basis and initial final time, so every NLP
        of one problem (certification rounds add points) gets the same W.
        """
        A = nlp.free_variable_basis(order=2)  # (N, nz): one joint's qdd per variable
        A = np.sqrt(nlp.weights)[:, None] * A
        nz = A.shape[1]
        if nz == 0:
            return cls(np.zeros((0, 0)), np.zeros((0, 0)), nlp.n, nlp.free_time)
        _, sigma, Vt = np.linalg.svd(A, full_matrices=False)
        # A deterministic sign: each singular vector's largest entry positive.
        lead = np.argmax(np.abs(Vt), axis=1)
        Vt = Vt * np.sign(Vt[np.arange(nz), lead])[:, None]
        top = float(sigma[0]) if sigma.size and sigma[0] > 0 else 1.0
        scale = top / np.maximum(sigma, top / AMPLIFICATION_MAX)
        Wz = Vt.T * scale[None, :]
        Wz_inv = Vt / scale[:, None]
        return cls(Wz, Wz_inv, nlp.n, nlp.free_time)

    @property
    def nz(self) -> int:
        return self.Wz.shape[0]

    def x(self, u: np.ndarray) -> np.ndarray:
        """Decision vector x of whitened coordinates u (exactly the x of the last :meth:`u`, given its u)."""
        last = self._last.get("u")
        if last is not None and last[0] == np.asarray(u, dtype=float).tobytes():
            return last[1].copy()  # W (W^-1 x) = x without rounding: the solver starts at the caller's x
        return self._apply(u, self.Wz)

    def u(self, x: np.ndarray) -> np.ndarray:
        """Whitened coordinates u of decision vector x."""
        u = self._apply(x, self.Wz_inv)
        self._last["u"] = (u.tobytes(), np.array(x, dtype=float))
        return u

    def _apply(self, v: np.ndarray, M: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        k = self.n * self.nz
        out = v.copy()
        out[:k] = (v[:k].reshape(self.n, self.nz) @ M.T).ravel()
        return out

    def columns(self, J: np.ndarray) -> np.ndarray:
        """A Jacobian (..., nx) with respect to x as one with respect to u: J W."""
        J = np.asarray(J, dtype=float)
        k = self.n * self.nz
        if k == J.shape[-1] and J.flags.c_contiguous:  # one product over every joint's block
            return (J.reshape(-1, self.nz) @ self.Wz).reshape(J.shape)
        lead = J.shape[:-1]
        moved = (J[..., :k].reshape(*lead, self.n, self.nz) @ self.Wz).reshape(*lead, k)
        return moved if k == J.shape[-1] else np.concatenate([moved, J[..., k:]], axis=-1)
