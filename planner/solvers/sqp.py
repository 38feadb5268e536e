"""Back-end "sqp" (the default): the Gauss-Newton SQP of :mod:`planner.solvers.sqp_core`.

The effort is a weighted sum of squared torques at the samples, so 2 J^T J from the
torque Jacobian (each cost term's ``gauss_newton``) is its Hessian but for the
second-order dynamics terms, at no extra cost; a structured secant update learns
the rest. Every constraint row goes to the core, scaled by its column's size (its
working set screens rows exactly, so ``refined`` hands it all of them), a bound's
rows in per-joint form (:mod:`planner.solvers.row_blocks`); the equalities likewise.
Few variables (12-200), thousands of cheap rows: each QP subproblem is small and dense.

The core works in whitened coordinates u, x = W u (:mod:`planner.nlp.coordinates`):
the paper's basis is nearly redundant at K >= 3 and, in the raw coefficients, the
Gauss-Newton matrix loses directions to rounding (Example 1 at K = 4..8: 15-35
iterations; whitened: 9 each). The Jacobians are moved to u before any product is
formed, and x goes back to the raw coefficients on return.

The objective includes a tiny regulariser (:func:`regulariser`): the integral of
the squared accelerations, weighted to REGULARISER of the cost's mean curvature at
the initial guess. It keeps the Gauss-Newton matrix positive definite on joints with
almost no inertia (wrists), whose motion effort alone leaves undetermined, so no
``accel_weight`` is needed; its share of the cost at the end is held below SHARE_MAX
(see the next paragraph), and it is never part of the reported cost.

Matching curvatures is no bound on the regulariser's share at the optimum: a long
chain's least-effort motion accelerates its light distal joints hard (8 unit links:
3.7 % of the cost at the first weight). So a round whose end point gives it more than
SHARE_MAX of the cost re-solves from there, warm, with the weight cut to SHARE_TARGET
of that cost (:func:`lighter`); the cost returned is then within about SHARE_MAX of
the unregularised optimum of that basin (E(x_w) - E(x*) <= w R(x*)).

Approach stage (cold starts only, x0 not given): the first round is solved first with
the regulariser APPROACH_WEIGHT x heavier, loosely (APPROACH_TOL), and the solve proper
starts from there. The heavy stage is close to the convex least-acceleration problem, so
it settles on the smooth motion's basin before effort's many local minima are met (a
homotopy on the weight; in one stage, because every further stage costs iterations):
panda (bench_solver's case) 679.518 -> 670.408 = slsqp's, 47 -> 33 iterations; 8-link
chain 4868 -> 3490 (slsqp 3840 at its iteration limit); ur5 the same 857.6346 in 27
iterations instead of 23; Example 1 the same J in 13 instead of 9; 20 seeded ur5 and
panda pairs all succeed, panda's sum of costs -0.11 %, ur5's -0.02 %. A warm start
(x0, a previous plan, the next K of terms="auto", a perturbed multi-start) keeps the
basin it was given: no approach stage. (Torque bounds of a cold solve come in by
continuation: :mod:`planner.solvers.kinematic_first`.)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.model.result import Status
from planner.nlp.coordinates import Whitening
from planner.nlp.costs import Acceleration
from planner.nlp.program import NLP, Samples
from planner.solvers.common import needs_dynamics, stacked_equalities
from planner.solvers.outcome import Options, Outcome, Round
from planner.solvers.row_blocks import JointRows, QuantityRows, StackedRows
from planner.solvers.sqp_core import Rows, SQPOptions, SQPProblem, minimize_sqp

REGULARISER = 1e-6  # share of the scaled cost (1 at the initial guess)
SHARE_MAX = 1e-4  # largest share of the cost the regulariser may take at a round's end point
SHARE_TARGET = 1e-5  # its share of the cost after re-weighting (well below SHARE_MAX)
REWEIGHTS = 4  # re-solves with a lighter regulariser, at most, per round
APPROACH_WEIGHT = 1e5  # the approach stage's regulariser, relative to the final one (cold starts)
APPROACH_TOL = 1e-3  # ... solved to this tolerance only: it picks the basin, the final stage converges
STATUS = {
    "success": Status.SUCCESS,
    "max_iterations": Status.MAX_ITERATIONS,
    "time_limit": Status.TIME_LIMIT,
    "infeasible": Status.INFEASIBLE,
    "failed": Status.FAILED,
}


def status_of(code: str) -> Status:
    """The core's status string as a Status (anything unlisted is "failed")."""
    return STATUS.get(code, Status.FAILED)


def regulariser(nlp: NLP, smp: Samples, costs: list) -> Acceleration:
    """w int sum_i qdd_i^2 dt, w making its curvature REGULARISER x the cost's at the guess ``smp``.

    The weight matches the traces of the two Gauss-Newton matrices (the cost's and the
    unweighted acceleration integral's) at the initial guess: the regulariser adds about
    REGULARISER of the cost's mean curvature in every direction (its share of the cost is
    bounded afterwards by :func:`lighter`), while directions the cost leaves flat (wrists) become
    well posed. (Scaling by the guess's cost instead over-weights it wherever the
    optimum accelerates far more than the cubic guess does, e.g. long chains.)
    """
    effort = float(np.trace(sum(c.gauss_newton(nlp, smp) for c in costs)))
    accel = float(np.trace(Acceleration(1.0).gauss_newton(nlp, smp)))
    weight = REGULARISER * effort / accel if accel > 0 and effort > 0 else REGULARISER
    return Acceleration(weight, name="regulariser")


def lighter(reg: Acceleration, share: float) -> Acceleration:
    """``reg`` re-weighted to SHARE_TARGET of the cost, from its ``share`` of it at a point."""
    return Acceleration(reg.weight * SHARE_TARGET / share, name=reg.name)


def scaled_rows(nlp: NLP, constraints: list, whitening: Whitening | None = None):
    """g >= 0 of every row of every constraint, each divided by its column's size, and J.

    With ``whitening`` the rows are functions of u, x = W u, and J is with respect to u.
    """
    if not constraints:
        return None
    dynamics = needs_dynamics(constraints)
    scales = [c.column_scale() for c in constraints]
    nx = nlp.nx
    # Rows affine in the coefficients have a constant Jacobian at a fixed final time: built once.
    constant = [c.affine_in_coefficients and not nlp.free_time for c in constraints]
    kept: dict[int, np.ndarray | JointRows | QuantityRows] = {}
    columns = None if whitening is None else whitening.Wz  # rows' Jacobians are linear in the samples'

    def scaled_jacobian(k: int, c, s: np.ndarray, smp) -> np.ndarray | JointRows | QuantityRows:
        if k in kept:
            return kept[k]
        per_joint = c.joint_columns()  # a bound: its rows in per-joint form (planner.solvers.row_blocks)
        if per_joint is not None and constant[k]:  # kinematic, fixed final time: one basis row per point
            D = c.solver_points(nlp.free_variable_basis(c.kinematic_order, "constraints"))
            J = JointRows(D if whitening is None else D @ whitening.Wz, per_joint[0], per_joint[1] / s, nx)
        elif per_joint is not None:  # torques (or a free final time): that quantity's Jacobian
            J = QuantityRows(c.solver_points(smp.jacobian(c.quantity)), per_joint[0], per_joint[1] / s)
        else:
            J = (c.jacobian(smp).reshape(-1, c.columns, nx) / s[None, :, None]).reshape(-1, nx)
        if constant[k]:
            kept[k] = J
        return J

    def rows(v: np.ndarray, jac: bool):
        x = v if whitening is None else whitening.x(v)
        smp = nlp.evaluate(x, derivatives=jac, grid="constraints", dynamics=dynamics, columns=columns)
        g = np.concatenate(
            [(c.margins(smp).reshape(-1, c.columns) / s).ravel() for c, s in zip(constraints, scales)]
        )
        if not jac:
            return g, None
        J = [scaled_jacobian(k, c, s, smp) for k, (c, s) in enumerate(zip(constraints, scales))]
        return g, StackedRows(J)

    return rows


def equality_rows(nlp: NLP, equalities: list, x_ref: np.ndarray) -> Rows | None:
    """h(x) = 0 of every equality as the core's rows (those no variable moves at ``x_ref`` left out)."""
    efun, ejac = stacked_equalities(equalities, nlp, x_ref)
    if efun is None:
        return None

    def rows(x: np.ndarray, jac: bool):
        return efun(x), (ejac(x) if jac else None)

    return rows


def in_whitened(rows: Rows | None, W: Whitening) -> Rows | None:
    """``rows`` of x as rows of u, x = W u: the values at W u and the Jacobian J W."""
    if rows is None:
        return None

    def rows_of_u(u: np.ndarray, jac: bool):
        g, J = rows(W.x(u), jac)
        return g, (None if J is None else W.columns(J))

    return rows_of_u


def core_bounds(nlp: NLP) -> tuple[np.ndarray, np.ndarray]:
    """The NLP's simple bounds as the core's (lower, upper) arrays, +-inf where unbounded.

    Only a free final time is bounded, and its column is the same in x and in u.
    """
    bounds = nlp.bounds()
    lower = np.array([-np.inf if b[0] is None else b[0] for b in bounds])
    upper = np.array([np.inf if b[1] is None else b[1] for b in bounds])
    return lower, upper


def feasibility_tolerance(constraints: list, equalities: list) -> float:
    """A tenth of the tightest dense-check tolerance, in the scaled rows' units (at most 1e-8)."""
    tols = [0.1 * c.tolerance / float(np.max(c.column_scale(), initial=1.0)) for c in constraints]
    tols += [0.1 * e.tolerance for e in equalities]
    return min([1e-8, *tols])


def run(rnd: Round, x: np.ndarray, options: Options) -> Outcome:
    """One round from x: every row, the regulariser, the solve's deadline and callback."""
    nlp, objective, ctx = rnd.nlp, rnd.objective, rnd.context
    costs = list(objective.costs)
    regularised = ctx is not None and ctx.regulariser is not None
    if regularised:
        costs.append(ctx.regulariser)
    scale = objective.scale
    W = Whitening.of(nlp)  # the core works in u, x = W u (planner.nlp.coordinates)

    # With torque rows, one evaluation on the "constraints" grid (the samples and the points
    # added) serves the cost and the rows; the rows' own evaluate() then hits its cache.
    # Without, the cost's RNEA runs on the samples only and the rows' evaluation is kinematic
    # (the README ur5 problem's 458 added points are its velocity limits').
    grid = "constraints" if needs_dynamics(rnd.constraints) else "samples"

    def value(u: np.ndarray) -> float:
        smp = nlp.on_samples(nlp.evaluate(W.x(u), derivatives=False, grid=grid))
        return scale * sum(c.value(nlp, smp) for c in costs)

    # The regulariser is quadratic in x at a fixed final time: its Gauss-Newton matrix is
    # its exact, constant Hessian, an (N n x nx) product (O(n^3)) worth building once.
    unit_curvature: list[np.ndarray] = []

    def curvature(c, smp) -> np.ndarray:
        if not (regularised and c is costs[-1]) or nlp.free_time:
            return c.gauss_newton(nlp, smp)
        if not unit_curvature:
            unit_curvature.append(replace(c, weight=1.0).gauss_newton(nlp, smp))
        return c.weight * unit_curvature[0]  # = c.gauss_newton(nlp, smp), bit for bit

    def derivatives(u: np.ndarray):
        # Whitened on the constraints grid, then cut to the samples: the rows' Jacobians at
        # this x are read from the same whitened evaluation (see scaled_rows).
        smp = nlp.on_samples(nlp.evaluate(W.x(u), grid=grid, columns=W.Wz))
        f = scale * sum(c.value(nlp, smp) for c in costs)
        grad = scale * sum(c.gradient(nlp, smp) for c in costs)
        return f, grad, scale * sum(curvature(c, smp) for c in costs)

    def notify(it, u, f, theta, step):
        if ctx is None:
            return
        ctx.iterations += 1
        if options.callback is not None:
            cost = objective.value(nlp.evaluate(W.x(u), derivatives=False))
            options.callback(ctx.iterations, float(cost), float(theta), float(step))

    eq = in_whitened(equality_rows(nlp, rnd.equalities, x), W)
    ineq = scaled_rows(nlp, rnd.constraints, W)
    problem = SQPProblem(nlp.nx, value, derivatives, ineq, eq, *core_bounds(nlp))
    settings = SQPOptions(
        maxiter=options.maxiter or 500, tol=options.tol or 1e-10,
        feas_tol=feasibility_tolerance(rnd.constraints, rnd.equalities),
        deadline=None if ctx is None else ctx.deadline, callback=notify,
        state=None if ctx is None else ctx.warm,
    )  # fmt: skip
    u0, nit, nfev = W.u(x), 0, 0
    if regularised and ctx.cold and ctx.warm is None:  # the approach stage (module docstring)
        final = costs[-1]
        costs[-1] = replace(final, weight=APPROACH_WEIGHT * final.weight)
        approach = minimize_sqp(problem, u0, replace(settings, tol=APPROACH_TOL))
        costs[-1] = final
        nit, nfev = approach.nit, approach.nfev
        if approach.status == "time_limit":
            return Outcome(W.x(approach.x), status_of(approach.status), approach.message, nit, nfev)
        if approach.status == "success":
            u0, settings.state = approach.x, approach.state
    out = minimize_sqp(problem, u0, settings)
    nit, nfev = nit + out.nit, nfev + out.nfev
    for _ in range(REWEIGHTS if regularised else 0):
        if out.status != "success":
            break
        smp = nlp.evaluate(W.x(out.x), derivatives=False)
        effort = sum(c.value(nlp, smp) for c in objective.costs)
        share = ctx.regulariser.value(nlp, smp) / effort if effort > 0 else 0.0
        if share <= SHARE_MAX:
            break
        ctx.regulariser = costs[-1] = lighter(ctx.regulariser, share)
        settings.state = out.state
        out = minimize_sqp(problem, out.x, settings)
        nit, nfev = nit + out.nit, nfev + out.nfev
    if ctx is not None:  # the next round (more points) starts with this one's model and penalty
        ctx.warm = out.state
    return Outcome(W.x(out.x), status_of(out.status), out.message, nit, nfev)
