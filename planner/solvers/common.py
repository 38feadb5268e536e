"""What the back-ends share: the scaled objective, the whitening preconditioner, stacked constraints."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.nlp.path import PathConstraint
from planner.nlp.program import NLP, Samples

Vector = Callable[[np.ndarray], np.ndarray]


def needs_dynamics(constraints: list[PathConstraint]) -> bool:
    """True when any constraint reads torques, so its samples need RNEA."""
    return any(c.needs_dynamics for c in constraints)


class Objective:
    """Sum of the cost terms ``costs``, scaled so that the initial guess costs 1."""

    def __init__(self, nlp: NLP, costs: list, scale: float) -> None:
        self.nlp, self.costs, self.scale = nlp, costs, scale

    def value(self, smp: Samples) -> float:
        """Unscaled total cost at the samples (the cost's unit, effort [N^2 m^2 s])."""
        return sum(cost.value(self.nlp, smp) for cost in self.costs)

    def fun_and_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Scaled cost and its gradient (nx,) at x."""
        smp = self.nlp.evaluate(x)
        grad = sum(cost.gradient(self.nlp, smp) for cost in self.costs)
        return self.value(smp) * self.scale, grad * self.scale


def preconditioner(nlp: NLP, smp: Samples, weights: np.ndarray, scale: float) -> np.ndarray:
    """Matrix P, x = x0 + P u, making the effort's Gauss-Newton Hessian the identity in u.

    The effort is a sum of squared torques, so near x0 its Hessian is about
    2 T sum_j w_j dtau_j^T W dtau_j. Whitening by its Cholesky factor makes the
    solver's initial identity Hessian right there, which cuts SLSQP's iterations
    several-fold; the sqp feasibility search uses it as its metric. The final time is
    scaled on its own so its bounds stay bounds.
    """
    T, nx, nz = smp.duration, nlp.nx, nlp.n * nlp.nz
    root = np.sqrt(nlp.weights)[:, None, None] * smp.dtau * np.sqrt(weights)[None, :, None]
    hess = 2.0 * T * scale * np.einsum("jrx,jry->xy", root, root)
    P = np.eye(nx)
    block = hess[:nz, :nz]
    ridge = 1e-9 * max(np.trace(block) / max(nz, 1), 1e-12)
    try:
        P[:nz, :nz] = np.linalg.inv(np.linalg.cholesky(block + ridge * np.eye(nz)).T)
    except np.linalg.LinAlgError:  # not positive definite: diagonal scaling instead
        P[:nz, :nz] = np.diag(1.0 / np.sqrt(np.maximum(np.diag(block), ridge)))
    if nlp.free_time:
        P[-1, -1] = 1.0 / np.sqrt(max(hess[-1, -1], 1e-12))
    return P


def stacked(constraints: list[PathConstraint], active: list[np.ndarray | None], nlp: NLP):
    """Margins g(x) >= 0 of the active rows of every constraint (None: all), and their Jacobian."""
    pairs = [(c, a) for c, a in zip(constraints, active, strict=True) if a is None or a.any()]
    dynamics = needs_dynamics([c for c, _ in pairs])

    def fun(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.concatenate([c.margins(smp, a) for c, a in pairs])

    def jac(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.vstack([c.jacobian(smp, a) for c, a in pairs])

    return (fun, jac) if pairs else (None, None)


def stacked_equalities(equalities: list, nlp: NLP, x_ref: np.ndarray | None = None):
    """Residuals r(x) = 0 of every equality constraint (on the events grid), and their Jacobian.

    With ``x_ref``, rows that are met there and that no variable moves (zero Jacobian
    row: the z of a planar arm's tip) are left out, since SLSQP (and any QP's
    equality block) fails on a rank-deficient equality set; the final check still reads every row.
    """
    keep = None
    if equalities and x_ref is not None:
        smp = nlp.evaluate(x_ref, grid="events", dynamics=False)
        r = np.concatenate([e.residuals(smp) for e in equalities])
        J = np.vstack([e.jacobian(smp) for e in equalities])
        tol = np.concatenate([np.full(e.residuals(smp).size, e.tolerance) for e in equalities])
        keep = ~((np.abs(J).max(axis=1) < 1e-12) & (np.abs(r) <= tol))
        if not keep.any():
            return None, None

    def fun(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="events", dynamics=False)
        out = np.concatenate([e.residuals(smp) for e in equalities])
        return out if keep is None else out[keep]

    def jac(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="events", dynamics=False)
        out = np.vstack([e.jacobian(smp) for e in equalities])
        return out if keep is None else out[keep]

    return (fun, jac) if equalities else (None, None)


def shifted_bounds(nlp: NLP, x0: np.ndarray, P: np.ndarray) -> list[tuple[float | None, float | None]]:
    """The NLP's bounds on x in the whitened u of x = x0 + P u (only tf is bounded; P is diagonal there)."""
    out = []
    for i, (lo, hi) in enumerate(nlp.bounds()):
        shift = lambda b, i=i: None if b is None else (b - x0[i]) / P[i, i]  # noqa: E731
        out.append((shift(lo), shift(hi)))
    return out


class Whitened:
    """The round's cost, inequalities and equalities as functions of u, x = x0 + P u."""

    def __init__(self, rnd, x0: np.ndarray, P: np.ndarray) -> None:
        self.x0, self.P = x0, P
        self.objective = rnd.objective
        self.fun, self.jac = stacked(rnd.constraints, rnd.active, rnd.nlp)
        self.efun, self.ejac = stacked_equalities(rnd.equalities, rnd.nlp, x0)
        self.bounds = shifted_bounds(rnd.nlp, x0, P)

    def x(self, u: np.ndarray) -> np.ndarray:
        """The decision vector of u."""
        return self.x0 + self.P @ u

    def cost(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """Scaled cost and its gradient in u."""
        value, grad = self.objective.fun_and_grad(self.x(u))
        return value, self.P.T @ grad

    def ineq(self, u: np.ndarray) -> np.ndarray:
        """Inequality margins at u."""
        return self.fun(self.x(u))

    def ineq_jac(self, u: np.ndarray) -> np.ndarray:
        """Their Jacobian in u."""
        return self.jac(self.x(u)) @ self.P

    def eq(self, u: np.ndarray) -> np.ndarray:
        """Equality residuals at u."""
        return self.efun(self.x(u))

    def eq_jac(self, u: np.ndarray) -> np.ndarray:
        """Their Jacobian in u."""
        return self.ejac(self.x(u)) @ self.P
