"""Phase 1: is there a feasible trajectory at all, and if not, which constraint is to blame?

When the solver stops at a point that violates a constraint, a least-violation search
(minimise the worst scaled violation, by the sqp core whatever the method) decides
between "infeasible" (the diagnosis names the constraint that cannot be met, found by
trying each on its own, and by how much) and a feasible start for a second solve. An
unreachable goal is recognised by a least-squares fit of the equalities alone.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.model.result import Status
from planner.nlp.program import NLP
from planner.solvers import sqp
from planner.solvers.certify import added_points, check_samples, ranked, refined, violations
from planner.solvers.common import preconditioner, stacked_equalities
from planner.solvers.outcome import Outcome, SolveContext
from planner.solvers.sqp import core_bounds, equality_rows, feasibility_tolerance, scaled_rows
from planner.solvers.sqp_core import SQPOptions, SQPProblem, minimize_sqp

ALONE_MAXITER, ALONE_TOL = 100, 1e-3  # per round, the effort solve that checks a torque bound alone
PROXIMAL_WEIGHT = 1e-4  # weight of |u|^2/2, keeps the least-violation search near its start


def unmet_equalities(nlp: NLP, equalities: list, x0: np.ndarray) -> Outcome | None:
    """None if the equality constraints alone can be met; else their least-squares point, as a failure.

    An unreachable goal makes every constrained search wander; a least-squares fit of
    the equalities alone (no limits, no cost) tells at once, and by how much.
    """
    from scipy.optimize import least_squares  # here: the default path needs none of scipy.optimize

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
    """A trajectory meeting every row of ``constraints``, or the least violating one, by the sqp core.

    From ``ctx.guess``: minimise the worst scaled violation of every row of every
    column (none screened out; the core's working set screens them exactly) subject to
    the equalities, plus a small proximal term PROXIMAL_WEIGHT |u|^2 / 2 on the
    whitened step u (x = x0 + P u) that keeps the search near its start. The core's
    elastic QP subproblem is exactly this problem's: at penalty rho it minimises the
    linearised worst violation, and "infeasible" is its local minimum. It stops at the
    first feasible iterate (any feasible point will do for phase 2), then, if the dense check
    finds violations between the constraint points, again with those instants added. A start that
    passes the dense check is returned as is. Ends "success" if the point passes the
    dense check, else "infeasible": the violations left there are the honest measure of
    how far the problem is from feasible.
    """
    x0, equalities = ctx.guess, ctx.equalities
    if not violations(nlp, x0, constraints, equalities):  # the start itself is feasible
        return Outcome(x=x0, status=Status.SUCCESS, message="the start is feasible")
    P = preconditioner(nlp, nlp.evaluate(x0), nlp.problem.weights, ctx.scale)
    Pinv = np.linalg.inv(P)
    metric = PROXIMAL_WEIGHT * (Pinv.T @ Pinv)  # the proximal term's Hessian in x

    def objective(x: np.ndarray) -> float:
        u = Pinv @ (x - x0)
        return 0.5 * PROXIMAL_WEIGHT * float(u @ u)

    def derivatives(x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        return objective(x), metric @ (x - x0), metric

    eq = equality_rows(nlp, equalities, x0)
    settings = SQPOptions(
        maxiter=ctx.options.maxiter or 500, tol=1e-12,
        feas_tol=feasibility_tolerance(constraints, equalities), stop_feasible=True, deadline=ctx.deadline,
    )  # fmt: skip
    x, nit, nfev, rows_nlp = x0, 0, 0, nlp
    for _ in range(ctx.options.refine + 1):  # the rows at the samples, then where the dense check fails
        rows = scaled_rows(rows_nlp, constraints)
        problem = SQPProblem(nlp.nx, objective, derivatives, rows, eq, *core_bounds(nlp))
        out = minimize_sqp(problem, x, settings)
        x, nit, nfev = np.asarray(out.x, dtype=float), nit + out.nit, nfev + out.nfev
        if out.status == "time_limit":
            return Outcome(
                x=x, status=Status.TIME_LIMIT, nit=int(nit), nfev=int(nfev),
                message="the time limit was reached while searching for a trajectory that meets every "
                "constraint (phase 1); this one violates them least so far",
            )  # fmt: skip
        dense = check_samples(rows_nlp, x, constraints)
        if out.status != "success" or all(c.worst(dense) >= -c.tolerance for c in constraints):
            break
        # Feasible at the constraint points, not between them (a velocity peak between
        # samples: kinova's state box left 6e-4 rad/s, and velocity limits were blamed alone).
        points = added_points(rows_nlp, dense, constraints)  # as the solve's own refinement
        if not points.size:
            break
        rows_nlp = rows_nlp.with_extra_points(points)
    feasible = not violations(nlp, x, constraints, equalities)
    return Outcome(
        x=x, status=Status.SUCCESS if feasible else Status.INFEASIBLE, nit=int(nit), nfev=int(nfev),
        message="no trajectory of this form meets every constraint; this one violates them least",
    )  # fmt: skip


def diagnose(nlp: NLP, ctx: SolveContext, x: np.ndarray) -> tuple[str, int, int]:
    """Name what makes a problem infeasible; returns (message, nit, nfev) of the searches run.

    Each constraint violated at the least-violating point ``x`` is searched again on its
    own (with the equalities): those still violated alone are the culprits. A torque bound
    still violated is checked once more by the effort solve with it alone from the plan
    without constraints (its least violation from the cubic is often a local minimum). The
    amounts quoted are those of ``x``, the trajectory the result reports.
    """
    nit = nfev = 0
    dense = check_samples(nlp, x, ctx.constraints)
    violated = [c for c in ctx.constraints if c.worst(dense) < -c.tolerance]
    culprits = []
    unconstrained: np.ndarray | None = None  # the plan without any constraint (torque bounds' start)
    timed_out = False
    for c in violated:
        least = least_violation(nlp, [c], ctx)
        nit, nfev = nit + least.nit, nfev + least.nfev
        if least.status == Status.TIME_LIMIT:
            timed_out = True
            break
        if c.needs_dynamics and violations(nlp, least.x, [c], ctx.equalities):
            # From the cubic, the least torque violation is often a local minimum, and from the
            # plan without limits too (ur5, torque limits at 90 % of that plan's peaks: stuck
            # after 6 steps), while the effort solve with the bound alone from that plan (as
            # kinematic_first's second stage) meets it. Neither check reports to the callback.
            quiet = replace(ctx.options, callback=None)
            if unconstrained is None:
                free = replace(ctx, constraints=[], warm=None, cold=True, options=quiet)
                plan, _ = refined(nlp, free, ctx.guess, sqp.run, False)
                unconstrained, nit, nfev = np.asarray(plan.x, dtype=float), nit + plan.nit, nfev + plan.nfev
                if plan.status == Status.TIME_LIMIT:
                    timed_out = True
                    break
            check = replace(quiet, maxiter=ALONE_MAXITER, tol=ALONE_TOL)  # any feasible point will do
            alone = replace(ctx, constraints=[c], warm=None, cold=False, options=check)
            least, _ = refined(nlp, alone, unconstrained, sqp.run, False)
            nit, nfev = nit + least.nit, nfev + least.nfev
            if least.status == Status.TIME_LIMIT:
                timed_out = True
                break
        if violations(nlp, least.x, [c], ctx.equalities):
            culprits.append(c)
    form = of_this_form(nlp)
    if timed_out:  # what was found before the time limit; the verdict on the others is open
        together = "; ".join(v.text for v in ranked(nlp, x, ctx.constraints, ctx.equalities))
        found = f": {', '.join(c.name for c in culprits)} cannot" if culprits else ""
        text = f"the time limit ended the search for those that cannot be met alone{found}"
        return f"{together} (these constraints cannot be met together {form}; {text})", nit, nfev
    if culprits:
        names = ", ".join(c.name for c in culprits)
        text = "; ".join(c.describe(dense) for c in culprits)
        return f"{text} ({names} cannot be met even without the other constraints {form})", nit, nfev
    together = "; ".join(v.text for v in ranked(nlp, x, ctx.constraints, ctx.equalities))
    return f"{together} (these constraints cannot be met together {form})", nit, nfev


def of_this_form(nlp: NLP) -> str:
    """What the verdict is about, and what may change it: the basis's K and the final time.

    The search is local and within the basis: bravo7 (0.5 rad/s velocity limits) has moves that
    no K = 2 plan in 2 s keeps within them, while K = 5 or a free final time does.
    """
    p = nlp.problem
    if nlp.free_time:
        lo, hi = p.tf_range
        time = f"tf in [{lo:g}, {hi:g}] s"
        hint = "more terms may"
    else:
        time = f"tf = {p.tf:g} s"
        hint = "more terms or a longer (or free) final time may"
    return f"by a plan with K = {p.terms} Fourier terms and {time}; {hint}"
