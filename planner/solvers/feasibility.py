"""Phase 1: is there a feasible trajectory at all, and if not, which constraint is to blame?

When the solver stops at a point that violates a constraint, a least-violation search
(minimise the worst scaled violation) decides between "infeasible" (the diagnosis names
the constraint that cannot be met, found by trying each on its own, and by how much)
and a feasible start for a second solve. An unreachable goal is recognised by a
least-squares fit of the equalities alone.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares, minimize

from planner.model.result import Status
from planner.nlp.program import NLP
from planner.solvers.certify import check_samples, ranked, violations
from planner.solvers.common import needs_dynamics, preconditioner, shifted_bounds, stacked_equalities
from planner.solvers.outcome import Outcome, SolveContext

PROXIMAL_WEIGHT = 1e-4  # weight of |u|^2/2, keeps the least-violation search near its start


def unmet_equalities(nlp: NLP, equalities: list, x0: np.ndarray) -> Outcome | None:
    """None if the equality constraints alone can be met; else their least-squares point, as a failure.

    An unreachable goal makes every constrained search wander; a least-squares fit of
    the equalities alone (no limits, no cost) tells at once, and by how much.
    """
    if not equalities:
        return None
    fun, jac = stacked_equalities(equalities, nlp)
    fit = least_squares(fun, x0, jac=jac, method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
    events = nlp.evaluate(fit.x, derivatives=False, grid="events", dynamics=False)
    unmet = [e for e in equalities if e.errors(events).max() > e.tolerance]
    if not unmet:
        return None
    text = "; ".join(e.describe(events) for e in unmet)
    names = ", ".join(e.name for e in unmet)
    return Outcome(
        x=fit.x, status=Status.INFEASIBLE, nit=int(fit.nfev), nfev=int(fit.nfev),
        message="the equality constraints cannot be met even without limits or cost",
        diagnosis=f"{text} (the closest any trajectory gets: {names} cannot be met)",
    )  # fmt: skip


def least_violation(nlp: NLP, constraints: list, ctx: SolveContext) -> Outcome:
    """The trajectory minimising the worst scaled violation v of every constraint row, by SLSQP.

    Variables (x, v) from ``ctx.guess``: minimise v (plus a small proximal term on the
    whitened step) subject to g_k(x) / scale_k + v >= 0 for every row of every column
    (none screened out) and the equalities; a start that passes the dense check is
    returned as is. v <= 0 at the end means a feasible point exists; otherwise the
    violations left there are the honest measure of how far the problem is from
    feasible. Ends "success" if it passes the dense check, else "infeasible".
    """
    x0, equalities = ctx.guess, ctx.equalities
    scales = [c.column_scale() for c in constraints]
    dynamics = needs_dynamics(constraints)
    P = preconditioner(nlp, nlp.evaluate(x0), nlp.problem.weights, ctx.scale)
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

    if not violations(nlp, x0, constraints, equalities):  # the start itself is feasible
        return Outcome(x=x0, status=Status.SUCCESS, message="the start is feasible")
    efun, ejac = stacked_equalities(equalities, nlp, x0)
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
    bounds = [*shifted_bounds(nlp, x0, P)[:nx], (0.0, None)]

    def objective(w: np.ndarray) -> tuple[float, np.ndarray]:
        u = w[:-1]
        return w[-1] + 0.5 * PROXIMAL_WEIGHT * float(u @ u), np.append(PROXIMAL_WEIGHT * u, 1.0)

    res = minimize(
        objective, np.append(np.zeros(nx), v0), jac=True, method="SLSQP",
        bounds=bounds, constraints=cons, options={"maxiter": ctx.options.maxiter or 500, "ftol": 1e-12},
    )  # fmt: skip
    x = x0 + P @ res.x[:-1]
    feasible = not violations(nlp, x, constraints, equalities)
    return Outcome(
        x=x, status=Status.SUCCESS if feasible else Status.INFEASIBLE, nit=int(res.nit), nfev=int(res.nfev),
        message="no trajectory of this form meets every constraint; this one violates them least",
    )  # fmt: skip


def diagnose(nlp: NLP, ctx: SolveContext, x: np.ndarray) -> tuple[str, int, int]:
    """Name what makes a problem infeasible; returns (message, nit, nfev) of the searches run.

    Each constraint violated at the least-violating point ``x`` is searched again on its
    own (with the equalities): those still violated alone are the culprits. The amounts
    quoted are those of ``x``, the trajectory the result reports.
    """
    nit = nfev = 0
    dense = check_samples(nlp, x, ctx.constraints)
    violated = [c for c in ctx.constraints if c.worst(dense) < -c.tolerance]
    culprits = []
    for c in violated:
        least = least_violation(nlp, [c], ctx)
        nit, nfev = nit + least.nit, nfev + least.nfev
        if violations(nlp, least.x, [c], ctx.equalities):
            culprits.append(c)
    if culprits:
        names = ", ".join(c.name for c in culprits)
        text = "; ".join(c.describe(dense) for c in culprits)
        return f"{text} ({names} cannot be met even without the other constraints)", nit, nfev
    together = "; ".join(v.text for v in ranked(nlp, x, ctx.constraints, ctx.equalities))
    return f"{together} (these constraints cannot be met together)", nit, nfev
