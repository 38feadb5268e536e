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

Inequality constraints (limits, obstacle distances) are enforced at the samples, then
checked on a dense grid evaluated from the closed form. Where the check finds a
violation between samples, those instants join the constraint points and the solve
resumes (``refine`` rounds at most; ``resample`` then doubles the samples). Equality
constraints (end-effector goal, via points) are SLSQP "eq" constraints at their
instants. A plan that fails the check is never "success".

When the solver stops at a point that violates a constraint, a phase-1 search
(minimise the worst scaled violation) decides between "infeasible" (the message names
the constraint that cannot be met, found by trying each on its own, and by how much)
and a feasible start for a second solve. An unreachable goal is recognised by a
least-squares fit of the equalities alone.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import Bounds, NonlinearConstraint, OptimizeResult, least_squares, minimize

from planner.constraints import PathConstraint, problem_constraints
from planner.costs import Acceleration, Duration, Effort, Posture
from planner.exceptions import InvalidInputError
from planner.goals import problem_equalities
from planner.nlp import NLP, Samples
from planner.problem import Problem
from planner.result import Result

METHODS = ("slsqp", "trust-constr", "nelder-mead")
PENALTY_WEIGHT = 1e4  # Nelder-Mead: weight of squared violations, cost scaled to 1 at the guess
PROXIMAL_WEIGHT = 1e-4  # phase 1: weight of |u|^2/2, keeps the least-violation search near its start


def solve(
    problem: Problem,
    method: str = "slsqp",
    *,
    maxiter: int | None = None,
    tol: float | None = None,
    x0: np.ndarray | None = None,
    refine: int = 5,
    resample: int = 0,
) -> Result:
    """Plan the trajectory of ``problem``; never raises for non-convergence or infeasibility.

    Args:
        problem: what to plan.
        method: one of ``METHODS``.
        maxiter: iteration limit per round (default 500; Nelder-Mead 20000).
        tol: convergence tolerance on the scaled cost (default 1e-12; Nelder-Mead 1e-10).
        x0: initial decision vector; default the cubic polynomial trajectory (ending at
            the inverse-kinematics solution for an end-effector goal).
        refine: at most this many rounds of dense-grid refinement.
        resample: if the dense check still fails after ``refine`` rounds, re-solve up to
            this many times with the samples doubled (2N - 1), from the last solution.

    Returns:
        A Result; ``success`` is False, with ``status`` and ``message`` saying why,
        when the solver did not converge, a constraint fails the dense check
        ("constraint_violated"), or the solver stopped at a point that violates a
        constraint ("infeasible", the message names the worst one and by how much).
    """
    method = _check_options(method, maxiter, tol, refine)
    if not isinstance(resample, (int, np.integer)) or isinstance(resample, bool) or resample < 0:
        raise InvalidInputError(f"resample must be a whole number >= 0, got {resample!r}")
    nlp = NLP(problem)
    terms = problem_costs(problem)
    constraints = problem_constraints(problem)
    equalities = problem_equalities(problem)
    start = time.perf_counter()
    guess = nlp.initial_guess() if x0 is None else np.asarray(x0, dtype=float)
    if guess.shape != (nlp.nx,) or not np.all(np.isfinite(guess)):
        raise InvalidInputError(f"x0 must be {nlp.nx} finite numbers, got shape {guess.shape}")
    initial = nlp.evaluate(guess)
    initial_cost = sum(t.value(nlp, initial) for t in terms)
    scale = 1.0 / initial_cost if initial_cost > 1e-12 else 1.0
    unmet = None
    if nlp.free_qf and not nlp.final_configuration_guess().converged:
        unmet = _unmet_equalities(nlp, equalities, guess)  # IK failed: is the goal reachable at all?
    if unmet is not None:
        res, nit, nfev = unmet, unmet.nit, unmet.nfev
    else:
        res, nlp, nit, nfev = _solve_certified(
            nlp, terms, constraints, equalities, guess, method, maxiter, tol, refine, resample, scale
        )
    res.nit, res.nfev = nit, nfev
    elapsed = time.perf_counter() - start
    return _result(problem, nlp, terms, constraints, equalities, res, method, initial_cost, elapsed)


def _solve_certified(
    nlp, terms, constraints, equalities, guess, method, maxiter, tol, refine, resample, scale
):
    """Refined solves (doubling the samples up to ``resample`` times), then phase 1 if they fail."""
    problem = nlp.problem
    nit = nfev = 0
    x = guess
    for round_ in range(int(resample) + 1):
        if round_:
            nlp = NLP(replace(problem, samples=2 * nlp.problem.samples - 1))
        objective = _Objective(nlp, terms, scale)
        res, nlp, counts = _refined(nlp, objective, constraints, equalities, x, method, maxiter, tol, refine)
        nit, nfev = nit + counts[0], nfev + counts[1]
        x = np.asarray(res.x, dtype=float)
        if _solver_status(method, res) != "success" or not _violations(nlp, x, constraints, equalities):
            break
    failed = method != "nelder-mead" and _solver_status(method, res) != "success"
    if not (failed and _violations(nlp, x, constraints, equalities)):
        return res, nlp, nit, nfev
    unmet = _unmet_equalities(nlp, equalities, guess)
    if unmet is not None:
        return unmet, nlp, nit + unmet.nit, nfev + unmet.nfev
    if not constraints:
        return res, nlp, nit, nfev
    # Phase 1: is there a feasible trajectory at all? Minimise the worst violation.
    least = _least_violation(nlp, constraints, equalities, guess, maxiter, scale)
    nit, nfev = nit + least.nit, nfev + least.nfev
    if _violations(nlp, least.x, constraints, equalities):
        least.diagnosis, counts = _diagnose(nlp, constraints, equalities, least.x, guess, maxiter, scale)
        return least, nlp, nit + counts[0], nfev + counts[1]
    if not np.array_equal(least.x, guess):  # feasible after all: phase 2 from the feasible point
        objective = _Objective(nlp, terms, scale)
        res, nlp, counts = _refined(
            nlp, objective, constraints, equalities, least.x, method, maxiter, tol, refine
        )
        nit, nfev = nit + counts[0], nfev + counts[1]
        if _solver_status(method, res) == "success" or not _violations(nlp, res.x, constraints, equalities):
            return res, nlp, nit, nfev
    # The optimiser lost its way from a feasible start (a degenerate cost, e.g. wrists with
    # almost no inertia: a small accel_weight helps). Return the feasible, unoptimised point.
    least.status, least.message = (
        8,
        (
            f"the optimiser failed from a feasible start ({res.message}); the trajectory returned "
            "meets every constraint but is not optimal (a small accel_weight often helps)"
        ),
    )
    return least, nlp, nit, nfev


def _unmet_equalities(nlp: NLP, equalities: list, x0: np.ndarray) -> OptimizeResult | None:
    """None if the equality constraints alone can be met; else their least-squares point, as a failure.

    An unreachable goal makes every constrained search wander; a least-squares fit of
    the equalities alone (no limits, no cost) tells at once, and by how much.
    """
    if not equalities:
        return None
    fun, jac = _stacked_equalities(equalities, nlp)
    fit = least_squares(fun, x0, jac=jac, method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    events = nlp.evaluate(fit.x, derivatives=False, grid="events", dynamics=False)
    unmet = [e for e in equalities if e.errors(events).max() > e.tolerance]
    if not unmet:
        return None
    text = "; ".join(e.describe(events) for e in unmet)
    names = ", ".join(e.name for e in unmet)
    return OptimizeResult(
        x=fit.x, status=4, nit=int(fit.nfev), nfev=int(fit.nfev), success=False,
        message="the equality constraints cannot be met even without limits or cost",
        diagnosis=f"{text} (the closest any trajectory gets: {names} cannot be met)",
    )  # fmt: skip


def _refined(nlp, objective, constraints, equalities, x, method, maxiter, tol, refine):
    """Solve, check on the dense grid, add the points around what fails, repeat.

    Each round screens the solver rows of torque and distance constraints at its
    starting point (rows near their bound only, see ``screen``, plus every row of a
    column violated in an earlier round); kinematic limits keep every row (cheap,
    and they stop a degenerate cost from carrying the motion far in one round);
    after it, the dense check reads every row, and the grid points within one sample
    interval of each local worst violation join the constraint points for the next
    round.
    """
    problem = nlp.problem
    dynamics = _dynamics(constraints)
    nit = nfev = 0
    sticky = [np.zeros(c.columns, dtype=bool) for c in constraints]  # columns once violated
    start = x
    for round_ in range(refine + 1):
        objective.nlp = nlp
        P = preconditioner(nlp, nlp.evaluate(x), problem.weights, objective.scale)
        rows = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=dynamics)
        active = [
            c.screen(rows) | k[None, :] if c.screened else None  # None: every row
            for c, k in zip(constraints, sticky, strict=True)
        ]
        if method == "nelder-mead":
            res = _nelder_mead(nlp, objective, constraints, equalities, active, x, maxiter, tol)
        else:
            res = _restarted(nlp, objective, constraints, equalities, active, x, method, maxiter, tol, P)
        nit += int(getattr(res, "nit", 0) or 0)
        nfev += int(getattr(res, "nfev", 0) or 0)
        x = np.asarray(res.x, dtype=float)
        if _solver_status(method, res) != "success":
            break
        dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=dynamics)
        if round_ == refine or all(c.worst(dense) >= -c.tolerance for c in constraints):
            break  # certified, or no round left to use new points in
        # A column violated once keeps all its rows from now on: a degenerate cost (wrists
        # with no inertia) would otherwise carry the motion past rows screened out anew.
        # If the round violated a column the solver never saw, its end point may be far
        # off (wild wrists) and a bad start for SLSQP: the next round starts where this
        # one did, with that column in (the round's end point is not returned then:
        # when rounds run out, ``res.x`` may still be the discarded one, and the dense
        # check reports it).
        unseen = False
        for k, c, a in zip(sticky, constraints, active, strict=True):
            violated = c.worst_columns(dense) < -c.tolerance
            unseen |= a is not None and bool(np.any(violated & ~a.any(axis=0)))
            k |= violated
        if unseen:  # discard the round: its point, and the points its violations would add
            x = start
            continue
        window = 1.0 / (problem.samples - 1)  # one sample interval either side
        found = [c.violation_points(dense, window) for c in constraints]
        points = np.setdiff1d(np.concatenate(found), nlp.extra_s)
        if points.size:
            nlp = nlp.with_extra_points(points)
        start = x
    return res, nlp, (nit, nfev)


LINE_SEARCH_FAILED = 8  # SLSQP: "Positive directional derivative for linesearch"
RESTARTS = 2


def _restarted(nlp, objective, constraints, equalities, active, x, method, maxiter, tol, P):
    """The gradient solve, restarted (at most RESTARTS times) where SLSQP's line search failed.

    SLSQP's quasi-Newton model goes stale on strongly curved constraint sets (a goal plus
    obstacles and limits); restarting from its last point with the whitening refreshed
    there is the standard remedy and usually converges in a few more iterations.
    """
    res = _gradient(nlp, objective, constraints, equalities, active, x, method, maxiter, tol, P)
    for _ in range(RESTARTS):
        if method != "slsqp" or res.status != LINE_SEARCH_FAILED or not np.all(np.isfinite(res.x)):
            break
        P = preconditioner(nlp, nlp.evaluate(res.x), nlp.problem.weights, objective.scale)
        again = _gradient(nlp, objective, constraints, equalities, active, res.x, method, maxiter, tol, P)
        again.nit, again.nfev = again.nit + res.nit, again.nfev + res.nfev
        res = again
    return res


def _least_violation(
    nlp: NLP, constraints: list, equalities: list, x0: np.ndarray, maxiter: int | None, scale: float
) -> OptimizeResult:
    """The trajectory minimising the worst scaled violation v of every constraint row, by SLSQP.

    Variables (x, v): minimise v (plus a small proximal term on the whitened step)
    subject to g_k(x) / scale_k + v >= 0 for every row of every column (none screened
    out) and the equalities; a start that passes the dense check is returned as is. v <= 0 at the end means a
    feasible point exists; otherwise the violations left there are the honest measure
    of how far the problem is from feasible. Returned with SLSQP status 4
    ("incompatible") unless it passes the dense check.
    """
    scales = [c.column_scale() for c in constraints]
    dynamics = _dynamics(constraints)
    P = preconditioner(nlp, nlp.evaluate(x0), nlp.problem.weights, scale)
    nx = nlp.nx

    def rows(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        # margins() and jacobian() without a mask are (rows, columns) flattened row-major.
        g = [(c.margins(smp).reshape(-1, c.columns) / s).ravel() for c, s in zip(constraints, scales)]
        J = [
            (c.jacobian(smp).reshape(-1, c.columns, nx) / s[None, :, None]).reshape(-1, nx)
            for c, s in zip(constraints, scales)
        ]
        return np.concatenate(g), np.vstack(J)

    if not _violations(nlp, x0, constraints, equalities):  # the start itself is feasible
        return OptimizeResult(x=x0, status=0, nit=0, nfev=0, fun=0.0, message="the start is feasible")
    efun, ejac = _stacked_equalities(equalities, nlp, x0)
    g0, _ = rows(x0)
    v0 = max(0.0, -float(g0.min())) if g0.size else 0.0
    cons = [
        {"type": "ineq", "fun": lambda w: rows(x0 + P @ w[:-1])[0] + w[-1],
         "jac": lambda w: np.hstack([rows(x0 + P @ w[:-1])[1] @ P, np.ones((g0.size, 1))])},
    ]  # fmt: skip
    if efun:
        zero = np.zeros((efun(x0).size, 1))
        cons.append({"type": "eq", "fun": lambda w: efun(x0 + P @ w[:-1]),
                     "jac": lambda w: np.hstack([ejac(x0 + P @ w[:-1]) @ P, zero])})  # fmt: skip
    bounds = [(None, None)] * nx + [(0.0, None)]
    for i, (lo, hi) in enumerate(nlp.bounds()):
        if lo is not None or hi is not None:
            shift = lambda b, i=i: None if b is None else (b - x0[i]) / P[i, i]  # noqa: E731
            bounds[i] = (shift(lo), shift(hi))

    def objective(w: np.ndarray) -> tuple[float, np.ndarray]:
        u = w[:-1]
        return w[-1] + 0.5 * PROXIMAL_WEIGHT * float(u @ u), np.append(PROXIMAL_WEIGHT * u, 1.0)

    res = minimize(
        objective, np.append(np.zeros(nx), v0), jac=True, method="SLSQP",
        bounds=bounds, constraints=cons, options={"maxiter": maxiter or 500, "ftol": 1e-12},
    )  # fmt: skip
    res.x = x0 + P @ res.x[:-1]
    feasible = not _violations(nlp, res.x, constraints, equalities)
    res.status = 0 if feasible else 4
    res.message = "no trajectory of this form meets every constraint; this one violates them least"
    return res


def _diagnose(nlp: NLP, constraints: list, equalities: list, x: np.ndarray, guess, maxiter, scale):
    """Name what makes a problem infeasible; returns (message, (nit, nfev)).

    Each constraint violated at the least-violating point ``x`` is searched again on its
    own (with the equalities): those still violated alone are the culprits. The amounts
    quoted are those of ``x``, the trajectory the result reports.
    """
    nit = nfev = 0
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=_dynamics(constraints))
    violated = [c for c in constraints if c.worst(dense) < -c.tolerance]
    culprits = []
    for c in violated:
        least = _least_violation(nlp, [c], equalities, guess, maxiter, scale)
        nit, nfev = nit + least.nit, nfev + least.nfev
        if _violations(nlp, least.x, [c], equalities):
            culprits.append(c)
    if culprits:
        names = ", ".join(c.name for c in culprits)
        text = "; ".join(c.describe(dense) for c in culprits)
        return f"{text} ({names} cannot be met even without the other constraints)", (nit, nfev)
    together = "; ".join(text for _, text in _violations(nlp, x, constraints, equalities))
    return f"{together} (these constraints cannot be met together)", (nit, nfev)


def _violations(nlp: NLP, x: np.ndarray, constraints: list, equalities: list) -> list[tuple[float, str]]:
    """(severity, message) of every constraint violated beyond tolerance on the dense grid, worst first."""
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=_dynamics(constraints))
    out = [(c.severity(dense), c.describe(dense)) for c in constraints if c.worst(dense) < -c.tolerance]
    if equalities:
        events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
        for e in equalities:
            err = float(e.errors(events).max())
            if err > e.tolerance:
                out.append((err / (0.01 if e.unit == "m" else 0.1), e.describe(events)))
    return sorted(out, key=lambda v: -v[0])


def _dynamics(constraints: list[PathConstraint]) -> bool:
    return any(c.needs_dynamics for c in constraints)


def problem_costs(problem: Problem) -> list:
    """The cost terms a Problem asks for: effort, plus optional regulariser and time."""
    terms: list = [Effort(problem.weights)]
    if problem.accel_weight > 0:
        terms.append(Acceleration(problem.accel_weight))
    if problem.time_weight > 0:
        terms.append(Duration(problem.time_weight))
    if problem.posture is not None and problem.posture_weight > 0:
        terms.append(Posture(problem.posture_weight, problem.posture))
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


def _stacked(constraints: list[PathConstraint], active: list[np.ndarray | None], nlp: NLP):
    """Margins g(x) >= 0 of the active rows of every constraint (None: all), and their Jacobian."""
    pairs = [(c, a) for c, a in zip(constraints, active, strict=True) if a is None or a.any()]
    dynamics = _dynamics([c for c, _ in pairs])

    def fun(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.concatenate([c.margins(smp, a) for c, a in pairs])

    def jac(x: np.ndarray) -> np.ndarray:
        smp = nlp.evaluate(x, grid="constraints", dynamics=dynamics)
        return np.vstack([c.jacobian(smp, a) for c, a in pairs])

    return (fun, jac) if pairs else (None, None)


def _stacked_equalities(equalities: list, nlp: NLP, x_ref: np.ndarray | None = None):
    """Residuals r(x) = 0 of every equality constraint (on the events grid), and their Jacobian.

    With ``x_ref``, rows that are met there and that no variable moves (zero Jacobian
    row: the z of a planar arm's tip) are left out, since SLSQP fails on a
    rank-deficient equality set; the final check still reads every row.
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


def _gradient(
    nlp, objective, constraints, equalities, active, guess, method, maxiter, tol, P
) -> OptimizeResult:
    fun, jac = _stacked(constraints, active, nlp)
    efun, ejac = _stacked_equalities(equalities, nlp, guess)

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
        if efun:
            cons.append({"type": "eq", "fun": lambda u: efun(guess + P @ u),
                         "jac": lambda u: ejac(guess + P @ u) @ P})  # fmt: skip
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
        if efun:
            cons.append(NonlinearConstraint(lambda u: efun(guess + P @ u), 0.0, 0.0,
                                            jac=lambda u: ejac(guess + P @ u) @ P))  # fmt: skip
        lb = [-np.inf if b[0] is None else b[0] for b in bounds]
        ub = [np.inf if b[1] is None else b[1] for b in bounds]
        res = minimize(
            f_u, u0, jac=True, method="trust-constr", bounds=Bounds(lb, ub), constraints=cons,
            options={"maxiter": maxiter or 500, "gtol": tol or 1e-9, "xtol": 1e-12},
        )  # fmt: skip
    res.x = guess + P @ res.x
    return res


def _nelder_mead(nlp, objective, constraints, equalities, active, guess, maxiter, tol) -> OptimizeResult:
    dynamics = _dynamics(constraints)

    def penalised(x: np.ndarray) -> float:
        value = objective.value(nlp.evaluate(x, derivatives=False)) * objective.scale
        smp = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=dynamics)
        for c, a in zip(constraints, active, strict=True):
            violation = np.minimum(c.margins(smp, a), 0.0)
            value += PENALTY_WEIGHT * float(violation @ violation)
        if equalities:
            events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
            for e in equalities:
                r = e.residuals(events)
                value += PENALTY_WEIGHT * float(r @ r)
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


def _result(problem, nlp, terms, constraints, equalities, res, method, initial_cost, elapsed) -> Result:
    x = np.asarray(res.x, dtype=float)
    smp = nlp.evaluate(x, derivatives=False)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=True)
    cost_terms = {t.name: t.value(nlp, smp) for t in terms}
    margins = {c.name: c.worst(dense) for c in constraints}
    extra: dict = {"constraint_points_added": int(nlp.extra_s.size)}
    if equalities:
        events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
        for e in equalities:  # an equality's margin is minus its largest error [m] or [rad]
            margins[e.name] = -float(e.errors(events).max())
    status = _solver_status(method, res)
    message = str(res.message)
    violated = _violations(nlp, x, constraints, equalities)
    detail = "; ".join(text for _, text in violated)
    if violated and status == "success":
        status, message = "constraint_violated", f"{detail} (on the dense check grid)"
    elif violated and getattr(res, "diagnosis", None):  # phase 1 found no feasible trajectory
        status, message = "infeasible", res.diagnosis
    elif violated:  # no evidence of infeasibility (e.g. Nelder-Mead): the solver's own status
        message = f"{detail} (solver stopped: {message})"
    elif status == "infeasible":  # the solver gave up, yet its last point meets every constraint
        status = "failed"
    extra.update(_extra(problem, nlp, constraints, margins))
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
        extra=extra,
    )


def _extra(problem: Problem, nlp: NLP, constraints: list, margins: dict) -> dict:
    """What the replay/plot tools and the user need besides the trajectory (see planner.io)."""
    extra: dict = {}
    if nlp.problem.samples != problem.samples:
        extra["samples"] = nlp.problem.samples
    if problem.obstacles:
        extra["obstacles"] = [o.to_dict() for o in problem.obstacles]
        extra["clearance"] = problem.clearance
    scenes = [c.scene for c in constraints if hasattr(c, "scene")]
    if scenes:
        extra["collision_geometry"] = scenes[0].geometry_source
    if problem.goal is not None:
        extra["frame"] = problem.goal.frame
        extra["goal"] = problem.goal.to_dict()
        ik = nlp.final_configuration_guess()
        extra["ik"] = {"converged": ik.converged, "position_error_m": ik.position_error,
                       "orientation_error_rad": ik.orientation_error, "q": ik.q}  # fmt: skip
    return extra
