"""Gauss-Newton SQP for small dense NLPs with many smooth inequality rows (the "sqp" core).

The problem, in the solver's own (scaled) units::

    minimise f(x)  subject to  g(x) >= 0 (m rows),  h(x) = 0,  lower <= x <= upper

with few variables (tens to a couple of hundred), possibly thousands of rows, and
a positive semi-definite model Hessian H supplied by the caller (for a sum of
squares, the Gauss-Newton matrix 2 J^T J). Nothing here knows about robots.

Each iteration solves one elastic (S-l-infinity) QP subproblem
(:mod:`planner.solvers.qp_subproblem`: whitened, over a working set of rows, daqp
with a piqp fallback) with the model Hessian B + mu diag(H): B = H + S, S a
structured secant estimate of what H misses (Dennis-Gay-Welsch update of the
Lagrangian's curvature, sized as in NL2SOL, used when it predicted the last step
better than H alone, eigenvalues clipped to keep B positive definite), mu a
Levenberg damping adapted to how well the model predicted, from MU0. (MU0 picks
the basin on non-convex cases: without sqp's approach stage, 1 took panda to SLSQP's
670.41 instead of 679.52 but left the 16-link chain at its iteration limit; 1e-3 is kept,
and the approach stage reaches 670.41.) Merit: the exact penalty
phi = f + rho theta (theta the worst violation). rho is raised ("steering") until
the step gets most of the least linearised violation; when no step can reduce the
violation twice in a row, the status is "infeasible" (a local minimum of it), or
"success" at the acceptable level if it is within rounding (:func:`acceptable`).

Globalisation: backtracking line search on phi (Armijo on the model's predicted
reduction), with one second-order correction of the full step (the Maratos effect
of curved rows); a failed line search, subproblem, iteration or time limit returns
the best feasible point found, never a worse one. After a full step, the next full
step is evaluated with its derivatives straight away (it is usually accepted: one
evaluation an iteration instead of two; Example 1 terms=auto 63 -> 49, the README
ur5 problem 46 -> 29, the same iterates). At convergence (feasible, model
decrease below ``tol`` relative to 1 + |f|) the last, tiny step is taken if it does
no harm.

Why not the alternatives (README ur5 problem, 36 variables, 3,588 rows): SLSQP
spends 14 of 15 s in its Fortran QP over every row; handing the full QP to a QP
solver costs 72 ms (piqp) to 23 s (osqp) per iteration; the working set brings it
to 0.36 ms (daqp). Pure Gauss-Newton converges linearly (26 iterations on Example
1, 9 with the secant part).

Deterministic: no randomness, stable sorts only, single-threaded QP solvers; the
caller keeps BLAS on one thread (planner.solvers.dispatch).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.solvers.qp_subproblem import Point, Step, Subproblem, violation
from planner.solvers.row_blocks import StackedRows
from planner.solvers.sqp_stops import ACCEPTABLE, STALLED, acceptable, stalled

RHO0 = 10.0  # initial penalty (cost scaled to about 1, rows scaled to their bound's size)
RHO_MAX = 1e6  # beyond it the QP solvers lose accuracy (v against |u|^2 / 2)
MU0, MU_MIN, MU_MAX = 1e-3, 1e-12, 1e8  # Levenberg damping, relative to diag(H)
ARMIJO = 1e-4
ALPHA_MIN = 1e-4
NO_STEP = "no step reduces the worst violation (a local minimum of it)"
Rows = Callable[[np.ndarray, bool], tuple[np.ndarray, np.ndarray | StackedRows | None]]


@dataclass
class SQPProblem:
    """The NLP as callables (see the module docstring); rows may be None when absent.

    ``objective(x)`` -> f; ``derivatives(x)`` -> (f, gradient (n,), model Hessian (n, n));
    ``inequalities(x, jacobian)`` -> (g (m,), J (m, n) or None), g >= 0 wanted;
    ``equalities(x, jacobian)`` -> (h (p,), Jh (p, n) or None), h = 0 wanted.
    """

    nx: int
    objective: Callable[[np.ndarray], float]
    derivatives: Callable[[np.ndarray], tuple[float, np.ndarray, np.ndarray]]
    inequalities: Rows | None = None
    equalities: Rows | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None


@dataclass
class SQPOptions:
    """maxiter: QP subproblems at most; tol: stationarity (model decrease) relative to 1 + |f|;
    feas_tol: worst row violation accepted; deadline: time.perf_counter() value at which to stop;
    callback(iteration, x, f, violation, step) once per iteration; qp: one of QP_BACKENDS;
    state: an outcome's ``state`` (secant model, penalty, damping) to start from;
    stop_feasible: end "success" at the first feasible iterate (phase 1 wants any such point).
    """

    maxiter: int = 500
    tol: float = 1e-10
    feas_tol: float = 1e-9
    deadline: float | None = None
    callback: Callable[[int, np.ndarray, float, float, float], None] | None = None
    qp: str = "daqp"
    state: dict | None = None
    stop_feasible: bool = False


@dataclass
class SQPOutcome:
    """x: the point returned; status: success, max_iterations, time_limit, infeasible, failed."""

    x: np.ndarray
    status: str
    message: str
    nit: int
    nfev: int
    cost: float
    violation: float
    history: list[tuple[int, float, float, float]] = field(default_factory=list)
    state: dict = field(default_factory=dict)


def minimize_sqp(problem: SQPProblem, x0: np.ndarray, options: SQPOptions | None = None) -> SQPOutcome:
    """Run the SQP from ``x0``; never raises for non-convergence (see SQPOutcome.status)."""
    opt = options or SQPOptions()
    n = problem.nx
    lo = np.full(n, -np.inf) if problem.lower is None else np.asarray(problem.lower, dtype=float)
    hi = np.full(n, np.inf) if problem.upper is None else np.asarray(problem.upper, dtype=float)
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    sub = Subproblem(opt.qp, opt.deadline)
    nfev = 0
    empty = np.zeros(0)

    def rows(fn: Rows | None, x: np.ndarray, jac: bool):
        if fn is None:
            return empty, (np.zeros((0, n)) if jac else None)
        return fn(x, jac)

    def trial(x: np.ndarray) -> Point:
        g, _ = rows(problem.inequalities, x, False)
        h, _ = rows(problem.equalities, x, False)
        return Point(x, float(problem.objective(x)), g, h, violation(g, h))

    def full(x: np.ndarray) -> Point:
        f, grad, H = problem.derivatives(x)
        g, J = rows(problem.inequalities, x, True)
        h, Jh = rows(problem.equalities, x, True)
        return Point(x, float(f), g, h, violation(g, h), grad, H, J, Jh)

    p = full(x)
    nfev += 1
    best: Point | None = p if p.theta <= opt.feas_tol else None
    rho, mu = RHO0, MU0
    S = np.zeros((n, n))  # secant estimate of the Lagrangian Hessian minus the model Hessian
    secant = False  # whether the model uses S (NL2SOL's choice: whichever predicted better)
    warm = opt.state or {}
    if np.shape(warm.get("S")) == (n, n):  # a previous run on the same variables
        S, secant = np.array(warm["S"], dtype=float), bool(warm["secant"])
        rho, mu = float(warm["rho"]), float(warm["mu"])
    history: list[tuple[int, float, float, float]] = []
    status, message = "max_iterations", f"iteration limit ({opt.maxiter}) reached"
    it = stalls = 0
    speculate = False  # whether the last accepted step was a full one (see the line search)

    def record(step: float) -> None:
        history.append((it, p.f, p.theta, step))
        if opt.callback is not None:
            opt.callback(it, p.x, p.f, p.theta, step)

    while it < opt.maxiter:
        if opt.deadline is not None and time.perf_counter() >= opt.deadline:
            status, message = "time_limit", "the time limit was reached"
            break
        it += 1
        if not (np.isfinite(p.f) and np.all(np.isfinite(p.grad)) and np.all(np.isfinite(p.H))):
            status, message = "failed", "the cost or its derivatives are not finite"
            break
        B = _positive_model(p.H, S) if secant else p.H
        diag = np.maximum(np.diag(p.H), 1e-12 * max(float(np.max(np.diag(p.H))), 1e-300))
        Hk = B + mu * np.diag(diag)
        step = sub.solve(p, Hk, rho, lo, hi)
        stuck = False  # no step can reduce the linearised violation
        if step.ok and step.v > opt.feas_tol:
            # Steering: the least linearised violation (penalty RHO_MAX), then the smallest
            # penalty (x10 steps) whose step gets most of that reduction.
            least = sub.solve(p, Hk, RHO_MAX, lo, hi) if rho < RHO_MAX else step
            if not least.ok:  # degenerate at a least-violation point (worst rows tied): judge by step
                stuck = step.v >= p.theta * (1.0 - 1e-6) - 1e-14
            else:
                stuck = least.v >= p.theta * (1.0 - 1e-6) - 1e-14
                target = least.v + 0.1 * max(p.theta - least.v, 0.0)
                while not stuck and step.v > max(target, opt.feas_tol) and rho < RHO_MAX:
                    rho = min(10.0 * rho, RHO_MAX)
                    step = least if rho >= RHO_MAX else sub.solve(p, Hk, rho, lo, hi)
                    if not step.ok:
                        break
        if not step.ok:
            mu = max(10.0 * mu, 1e-8)
            if mu > MU_MAX:
                status, message = "failed", "the QP subproblem could not be solved"
                break
            record(0.0)
            continue
        d, v = step.d, step.v
        gd, dHd = float(p.grad @ d), float(d @ Hk @ d)
        scale = opt.tol * (1.0 + abs(p.f))
        tiny = float(np.max(np.abs(d), initial=0.0)) <= 1e-14 * (1.0 + float(np.max(np.abs(p.x))))
        if (
            p.theta <= opt.feas_tol
            and v <= opt.feas_tol
            and ((abs(gd) <= scale and 0.5 * dHd <= scale) or tiny)
        ):
            status, message = "success", "converged: stationary and feasible"
            final = trial(np.clip(p.x + d, lo, hi))  # the last (tiny) step, if it does no harm
            nfev += 1
            if final.theta <= opt.feas_tol and final.f <= p.f:
                p = _with_derivatives_of(final, p)
            record(0.0)
            break
        if stuck and p.theta > opt.feas_tol:
            stalls += 1
            if stalls >= 2:  # twice in a row (once could be the damping's doing)
                if acceptable(p.theta, p.f, gd, dHd, opt.feas_tol):  # a violation within rounding
                    status, message = "success", ACCEPTABLE
                else:
                    status, message = "infeasible", NO_STEP
                record(0.0)
                break
            mu = max(10.0 * mu, 1e-6)
            record(0.0)
            continue
        stalls = 0
        pred = -(gd + 0.5 * dHd) + rho * (p.theta - v)
        phi = p.f + rho * p.theta
        alpha, accepted = 1.0, None
        while alpha >= ALPHA_MIN and pred > 0:
            # After a full step was taken, the next one likely is too: evaluate it with its
            # derivatives at once (one evaluation instead of two when it is accepted).
            ahead = speculate and alpha == 1.0
            t = (full if ahead else trial)(np.clip(p.x + alpha * d, lo, hi))
            nfev += 1
            phit = t.f + rho * t.theta
            if np.isfinite(phit) and phit <= phi - ARMIJO * alpha * pred:
                accepted = t
                break
            if alpha == 1.0 and (p.g.size or p.h.size) and np.all(np.isfinite(t.g)):
                # Second-order correction (against the Maratos effect of curved rows: torque
                # limits, distances, goals): the same QP with the rows' constants shifted by
                # their linearisation error along d, tried once at full length.
                shifted = Point(p.x, p.f, t.g - p.J @ d, t.h - p.Jh @ d, 0.0, p.grad, p.H, p.J, p.Jh)
                shifted.theta = violation(shifted.g, shifted.h)
                soc = sub.solve(shifted, Hk, rho, lo, hi)
                if soc.ok:
                    t = trial(np.clip(p.x + soc.d, lo, hi))
                    nfev += 1
                    phit = t.f + rho * t.theta
                    if np.isfinite(phit) and phit <= phi - ARMIJO * pred:
                        accepted = t
                        break
            alpha *= 0.5
        if accepted is None:
            # Converged if nothing is left to gain: no model decrease at all, or (at a feasible
            # point) none in the cost beyond tol, only the removal of a violation within
            # feas_tol that the QP's own accuracy cannot deliver (Example 1 state-constrained:
            # 15 failed searches, damping up to MU_MAX, on one CPU and none on another).
            if p.theta <= opt.feas_tol and (pred <= 0 or -(gd + 0.5 * dHd) <= scale):
                status, message = "success", "converged: no further decrease predicted"
                record(0.0)
                break
            mu = max(10.0 * mu, 1e-6)
            S *= 0.5  # the secant part may be what misleads the model
            if mu > MU_MAX and acceptable(p.theta, p.f, gd, dHd, opt.feas_tol):
                status, message = "success", ACCEPTABLE
                record(0.0)
                break
            if mu > MU_MAX:
                status, message = "failed", "the line search failed"
                break
            record(0.0)
            continue
        ratio = (phi - (accepted.f + rho * accepted.theta)) / max(alpha * pred, 1e-300)
        if alpha == 1.0 and ratio > 0.5:  # the model is good: trust it more
            mu = max(mu / 10.0, MU_MIN)
        elif alpha < 0.25 or ratio < 0.1:  # much worse than predicted: damp
            mu = min(mu * 4.0, MU_MAX)
        old = p
        speculate = alpha == 1.0
        if accepted.grad is None:
            p = full(accepted.x)
            nfev += 1
        else:
            p = accepted
        secant = _prefer_secant(old, p, step, S)
        S = _secant(S, old, p, step)
        if p.theta <= opt.feas_tol and (best is None or p.f <= best.f):
            best = p
        record(float(np.max(np.abs(p.x - old.x))))
        if opt.stop_feasible and p.theta <= opt.feas_tol:
            status, message = "success", "a feasible point was found"
            break
        if stalled(history, opt.feas_tol):
            status, message = "infeasible", STALLED
            break
    if status != "success" and best is not None and (p.theta > opt.feas_tol or best.f < p.f):
        p = best
    state = {"S": S, "secant": secant, "rho": rho, "mu": mu}
    return SQPOutcome(p.x, status, message, it, nfev, p.f, p.theta, history, state)


def _with_derivatives_of(t: Point, p: Point) -> Point:
    """Trial point ``t`` with the derivatives of the nearby point ``p`` (only read for reporting)."""
    return Point(t.x, t.f, t.g, t.h, t.theta, p.grad, p.H, p.J, p.Jh)


def _lagrangian_gradient(p: Point, step: Step) -> np.ndarray:
    """grad f - J^T lam - Jh^T lam_eq at ``p`` with the multipliers of ``step``."""
    out = p.grad.copy()
    if step.rows.size:
        out -= p.J[step.rows].T @ step.lam
    if step.lam_eq.size:
        out -= p.Jh.T @ step.lam_eq
    return out


def _lagrangian(p: Point, step: Step) -> float:
    out = p.f
    if step.rows.size:
        out -= float(step.lam @ p.g[step.rows])
    if step.lam_eq.size:
        out -= float(step.lam_eq @ p.h)
    return out


def _prefer_secant(old: Point, new: Point, step: Step, S: np.ndarray) -> bool:
    """True when H + S predicted the Lagrangian's change along the last step better than H."""
    s = new.x - old.x
    actual = _lagrangian(new, step) - _lagrangian(old, step)
    linear = float(_lagrangian_gradient(old, step) @ s)
    plain = linear + 0.5 * float(s @ old.H @ s)
    augmented = plain + 0.5 * float(s @ S @ s)
    return abs(augmented - actual) < abs(plain - actual)


def _secant(S: np.ndarray, old: Point, new: Point, step: Step) -> np.ndarray:
    """Structured secant update (Dennis, Gay and Welsch's, sized as in NL2SOL) of S.

    The model Hessian is H(x) + S: H the caller's Gauss-Newton matrix, S what it
    misses (second derivatives of the residuals, constraint curvature), learned
    from the Lagrangian's gradient change y along the step s: (H(x+) + S+) s = y.
    """
    s = new.x - old.x
    y = _lagrangian_gradient(new, step) - _lagrangian_gradient(old, step)
    ys = float(y @ s)
    if not np.isfinite(ys) or ys <= 1e-12 * float(np.linalg.norm(y) * np.linalg.norm(s)):
        return S
    target = y - new.H @ s  # what S s should be
    sSs = float(s @ S @ s)
    if sSs != 0.0:
        S = S * min(1.0, abs(float(s @ target)) / abs(sSs))
    r = target - S @ s
    rs = float(r @ s)
    S = S + (np.outer(r, y) + np.outer(y, r)) / ys - (rs / ys**2) * np.outer(y, y)
    return 0.5 * (S + S.T)


def _positive_model(H: np.ndarray, S: np.ndarray) -> np.ndarray:
    """H + S with its eigenvalues raised to a floor where below (see the comment).

    The secant part may be indefinite (second derivatives of torques, curved rows);
    clipping keeps what it adds along positive directions and makes the QP convex.
    """
    if not np.any(S):
        return H
    w, V = np.linalg.eigh(H + S)
    if w.min() > 0.0 and w.min() >= 1e-12 * w.max():
        return H + S
    # Clip at half the least curvature of H itself (the regulariser's, along wrists).
    floor = max(0.5 * float(np.linalg.eigvalsh(H)[0]), 1e-14 * max(float(np.max(np.diag(H))), 1e-300))
    if w.min() >= floor:
        return H + S
    return (V * np.maximum(w, floor)) @ V.T
