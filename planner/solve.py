"""``solve(problem, method=...)``: build the NLP, run a scipy solver, check, report.

Methods:
    ``"slsqp"`` (default): scipy's SLSQP with exact gradients, on variables whitened
        by the effort's Gauss-Newton Hessian at the initial guess (see
        :func:`preconditioner`). The NLP is small and dense and its constraints are
        smooth inequalities: SLSQP converges in a few dozen iterations.
    ``"trust-constr"``: scipy's trust-region interior-point method, exact gradients;
        slower here, kept for problems where SLSQP's line search struggles.
    ``"nelder-mead"``: the paper's simplex search, constraints as quadratic penalties;
        derivative-free, for comparison with the paper.

Constraints are enforced at the samples, then checked on a dense grid evaluated from
the closed form. Where the check finds a violation between samples, those instants
join the constraint points and the solve resumes (``refine`` rounds at most).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, OptimizeResult, minimize

from planner.constraints import SampleBounds, problem_constraints
from planner.costs import Acceleration, Duration, Effort
from planner.exceptions import InvalidInputError
from planner.nlp import NLP, Samples
from planner.problem import Problem
from planner.result import Result

METHODS = ("slsqp", "trust-constr", "nelder-mead")
PENALTY_WEIGHT = 1e4  # Nelder-Mead: weight of squared violations, cost scaled to 1 at the guess


def solve(
    problem: Problem,
    method: str = "slsqp",
    *,
    maxiter: int | None = None,
    tol: float | None = None,
    x0: np.ndarray | None = None,
    refine: int = 5,
) -> Result:
    """Plan the trajectory of ``problem``; never raises for non-convergence.

    Args:
        problem: what to plan.
        method: one of ``METHODS``.
        maxiter: iteration limit per round (default 500; Nelder-Mead 20000).
        tol: convergence tolerance on the scaled cost (default 1e-12; Nelder-Mead 1e-10).
        x0: initial decision vector; default the cubic polynomial trajectory.
        refine: at most this many rounds of dense-grid refinement.

    Returns:
        A Result; ``success`` is False, with ``status`` and ``message`` saying why,
        when the solver did not converge or a constraint fails the dense check.
    """
    method = _check_options(method, maxiter, tol, refine)
    nlp = NLP(problem)
    terms = problem_costs(problem)
    constraints = problem_constraints(problem)
    guess = nlp.initial_guess() if x0 is None else np.asarray(x0, dtype=float)
    if guess.shape != (nlp.nx,) or not np.all(np.isfinite(guess)):
        raise InvalidInputError(f"x0 must be {nlp.nx} finite numbers, got shape {guess.shape}")
    start = time.perf_counter()
    initial = nlp.evaluate(guess)
    initial_cost = sum(t.value(nlp, initial) for t in terms)
    objective = _Objective(nlp, terms, 1.0 / initial_cost if initial_cost > 1e-12 else 1.0)
    P = preconditioner(nlp, initial, problem.weights, objective.scale)
    nit = nfev = 0
    x = guess
    for _ in range(refine + 1):
        objective.nlp = nlp
        rows = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=_dynamics(constraints))
        active = [c.screen(rows) for c in constraints]
        if method == "nelder-mead":
            res = _nelder_mead(nlp, objective, constraints, active, x, maxiter, tol)
        else:
            res = _gradient(nlp, objective, constraints, active, x, method, maxiter, tol, P)
        nit += int(getattr(res, "nit", 0) or 0)
        nfev += int(getattr(res, "nfev", 0) or 0)
        x = np.asarray(res.x, dtype=float)
        if _solver_status(method, res) != "success":
            break
        dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=_dynamics(constraints))
        if all(c.worst(dense) >= -c.tolerance for c in constraints):
            break
        window = 1.0 / (problem.samples - 1)  # one sample interval either side
        found = [c.violation_points(dense, window) for c in constraints]
        points = np.setdiff1d(np.concatenate(found), nlp.extra_s)
        if points.size:
            nlp = nlp.with_extra_points(points)
        P = preconditioner(nlp, nlp.evaluate(x), problem.weights, objective.scale)
    res.nit, res.nfev = nit, nfev
    elapsed = time.perf_counter() - start
    return _result(problem, nlp, terms, constraints, res, method, initial_cost, elapsed)


def _dynamics(constraints: list[SampleBounds]) -> bool:
    return any(c.needs_dynamics for c in constraints)


def problem_costs(problem: Problem) -> list:
    """The cost terms a Problem asks for: effort, plus optional regulariser and time."""
    terms: list = [Effort(problem.weights)]
    if problem.accel_weight > 0:
        terms.append(Acceleration(problem.accel_weight))
    if problem.time_weight > 0:
        terms.append(Duration(problem.time_weight))
    return terms


def _check_options(method: str, maxiter: int | None, tol: float | None, refine: int) -> str:
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise InvalidInputError(f"unknown method {method!r}; allowed: {', '.join(METHODS)}")
    if maxiter is not None and (not isinstance(maxiter, (int, np.integer)) or maxiter < 1):
        raise InvalidInputError(f"maxiter must be a whole number >= 1, got {maxiter!r}")
    if tol is not None and not (np.isfinite(tol) and tol > 0):
        raise InvalidInputError(f"tol must be a positive number, got {tol!r}")
    if not isinstance(refine, (int, np.integer)) or refine < 0:
        raise InvalidInputError(f"refine must be a whole number >= 0, got {refine!r}")
    return method.lower()


class _Objective:
    """Sum of cost terms, scaled so that the initial guess costs 1."""

    def __init__(self, nlp: NLP, terms: list, scale: float) -> None:
        self.nlp, self.terms, self.scale = nlp, terms, scale

    def value(self, smp: Samples) -> float:
        return sum(term.value(self.nlp, smp) for term in self.terms)

    def fun_and_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        smp = self.nlp.evaluate(x)
        grad = sum(term.gradient(self.nlp, smp) for term in self.terms)
        return self.value(smp) * self.scale, grad * self.scale


def preconditioner(nlp: NLP, smp: Samples, weights: np.ndarray, scale: float) -> np.ndarray:
    """Matrix P, x = x0 + P u, making the effort's Gauss-Newton Hessian the identity in u.

    The effort is a sum of squared torques, so near x0 its Hessian is about
    2 T sum_j w_j dtau_j^T W dtau_j. Whitening by its Cholesky factor makes the
    solver's initial identity Hessian right there, which cuts SLSQP's iterations
    several-fold. The final time is scaled on its own so its bounds stay bounds.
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
    if nlp.free_tf:
        P[-1, -1] = 1.0 / np.sqrt(max(hess[-1, -1], 1e-12))
    return P


def _stacked(constraints: list[SampleBounds], active: list[np.ndarray], nlp: NLP):
    """Margins g(x) >= 0 of the active columns of every constraint, and their Jacobian."""
    pairs = [(c, a) for c, a in zip(constraints, active, strict=False) if a.any()]
    dynamics = _dynamics([c for c, _ in pairs])

    def fun(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.concatenate([c.margins(smp, a) for c, a in pairs])

    def jac(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.vstack([c.jacobian(smp, a) for c, a in pairs])

    return (fun, jac) if pairs else (None, None)


def _gradient(nlp, objective, constraints, active, guess, method, maxiter, tol, P) -> OptimizeResult:
    fun, jac = _stacked(constraints, active, nlp)

    def f_u(u):
        value, grad = objective.fun_and_grad(guess + P @ u)
        return value, P.T @ grad

    bounds = []
    for i, (lo, hi) in enumerate(nlp.bounds()):  # only tf is bounded; P is diagonal there
        shift = lambda b, i=i: None if b is None else (b - guess[i]) / P[i, i]  # noqa: E731
        bounds.append((shift(lo), shift(hi)))
    u0 = np.zeros(nlp.nx)
    if method == "slsqp":
        cons = [{"type": "ineq", "fun": lambda u: fun(guess + P @ u),
                 "jac": lambda u: jac(guess + P @ u) @ P}] if fun else []  # fmt: skip
        res = minimize(
            f_u, u0, jac=True, method="SLSQP", bounds=bounds, constraints=cons,
            options={"maxiter": maxiter or 500, "ftol": tol or 1e-12},
        )  # fmt: skip
    else:
        cons = (
            [NonlinearConstraint(lambda u: fun(guess + P @ u), 0.0, np.inf,
                                 jac=lambda u: jac(guess + P @ u) @ P)]
            if fun else []
        )  # fmt: skip
        lb = [-np.inf if b[0] is None else b[0] for b in bounds]
        ub = [np.inf if b[1] is None else b[1] for b in bounds]
        res = minimize(
            f_u, u0, jac=True, method="trust-constr", bounds=Bounds(lb, ub), constraints=cons,
            options={"maxiter": maxiter or 500, "gtol": tol or 1e-9, "xtol": 1e-12},
        )  # fmt: skip
    res.x = guess + P @ res.x
    return res


def _nelder_mead(nlp, objective, constraints, active, guess, maxiter, tol) -> OptimizeResult:
    dynamics = _dynamics(constraints)

    def penalised(x: np.ndarray) -> float:
        value = objective.value(nlp.evaluate(x, derivatives=False)) * objective.scale
        smp = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=dynamics)
        for c, a in zip(constraints, active, strict=False):
            violation = np.minimum(c.margins(smp, a), 0.0)
            value += PENALTY_WEIGHT * float(violation @ violation)
        return value

    limit = maxiter or 20000
    return minimize(
        penalised, guess, method="Nelder-Mead", bounds=nlp.bounds() if nlp.free_tf else None,
        options={"maxiter": limit, "maxfev": 2 * limit, "xatol": 1e-8, "fatol": tol or 1e-10,
                 "adaptive": nlp.nx > 10},
    )  # fmt: skip


def _solver_status(method: str, res: OptimizeResult) -> str:
    if method == "slsqp":
        return {0: "success", 9: "max_iterations", 4: "infeasible"}.get(res.status, "failed")
    if method == "trust-constr":
        return {1: "success", 2: "success", 0: "max_iterations"}.get(res.status, "failed")
    return {0: "success", 1: "max_iterations", 2: "max_iterations"}.get(res.status, "failed")


def _result(problem, nlp, terms, constraints, res, method, initial_cost, elapsed) -> Result:
    x = np.asarray(res.x, dtype=float)
    smp = nlp.evaluate(x, derivatives=False)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=True)
    cost_terms = {t.name: t.value(nlp, smp) for t in terms}
    margins = {c.name: c.worst(dense) for c in constraints}
    status = _solver_status(method, res)
    message = str(res.message)
    violated = [c for c in constraints if margins[c.name] < -c.tolerance]
    detail = "; ".join(
        f"{c.name} violated by {-margins[c.name]:.3g} on the dense check grid" for c in violated
    )
    if violated and status == "success":
        status, message = "constraint_violated", detail
    elif violated:
        message = f"{message}; {detail}"
    return Result(
        robot=problem.robot.source or problem.robot.name,
        joints=problem.robot.joints,
        trajectory=nlp.trajectory(x),
        cost=float(sum(cost_terms.values())),
        initial_cost=float(initial_cost),
        success=status == "success",
        status=status,
        message=message,
        method=method,
        nit=int(res.nit),
        nfev=int(res.nfev),
        solve_time_s=elapsed,
        x=x,
        t=smp.t,
        q=smp.q,
        qd=smp.qd,
        qdd=smp.qdd,
        tau=smp.tau,
        cost_terms=cost_terms,
        margins=margins,
        extra={"constraint_points_added": int(nlp.extra_s.size)},
    )
