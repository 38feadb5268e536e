"""Result assembly: from the final outcome of a solve to the public :class:`planner.Result`.

The status is the back-end's, overruled by the dense check: a solver "success" that
fails it becomes "constraint_violated"; a failure that phase 1 proved infeasible
becomes "infeasible" with phase 1's diagnosis as the message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.problem import LIMIT_FIELDS, Problem
from planner.model.result import Result, Status
from planner.nlp.program import NLP
from planner.solvers.certify import margins, ranked
from planner.solvers.outcome import Outcome, SolveContext


@dataclass(frozen=True)
class Timing:
    """The solve's wall time [s] (the guess's cost is recomputed on the dense grid, see dense_costs)."""

    elapsed_s: float


def final_status(outcome: Outcome, violated: list) -> tuple[Status, str]:
    """The Result's status and message from the outcome and the dense check's violations."""
    status, message = outcome.status, str(outcome.message)
    detail = "; ".join(v.text for v in violated)
    if violated and status == Status.SUCCESS:
        return Status.CONSTRAINT_VIOLATED, f"{detail} (on the dense check grid)"
    if violated and outcome.diagnosis:  # phase 1 found no feasible trajectory
        return Status.INFEASIBLE, outcome.diagnosis
    if violated:  # no evidence of infeasibility (e.g. Nelder-Mead): the solver's own status
        return status, f"{detail} (solver stopped: {message})"
    if status == Status.INFEASIBLE:  # the solver gave up, yet its last point meets every constraint
        return Status.FAILED, message
    return status, message


COST_GAP = 0.01  # relative difference of the sample-grid and dense-grid costs that is flagged


def dense_unweighted(nlp: NLP, costs: list, x: np.ndarray) -> dict[str, float]:
    """Each cost term at x, unweighted, integrated on the dense check grid (``check_factor`` x finer).

    The reported cost is this one, the integral the user asked for to the accuracy of
    the check grid, not the solver's quadrature on the samples.
    """
    dense = nlp.evaluate(np.asarray(x, dtype=float), derivatives=False, grid="dense", dynamics=True)
    return {c.name: float(c.unweighted(nlp, dense)) for c in costs}


def dense_costs(nlp: NLP, costs: list, x: np.ndarray) -> dict[str, float]:
    """Each cost term at x (weighted) integrated on the dense check grid."""
    return {name: float(c.weight) * v for c, (name, v) in zip(costs, dense_unweighted(nlp, costs, x).items())}


def result(problem: Problem, nlp: NLP, ctx: SolveContext, outcome: Outcome, timing: Timing) -> Result:
    """The Result of ``outcome`` (x on ``nlp``, the program with any refinement points)."""
    x = np.asarray(outcome.x, dtype=float)
    smp = nlp.evaluate(x, derivatives=False)
    unweighted = dense_unweighted(nlp, ctx.costs, x)
    weights = {c.name: float(c.weight) for c in ctx.costs}
    cost_terms = {name: weights[name] * value for name, value in unweighted.items()}
    on_samples = sum(c.value(nlp, smp) for c in ctx.costs)
    cost = float(sum(cost_terms.values()))
    worst = margins(nlp, x, ctx.constraints, ctx.equalities)
    status, message = final_status(outcome, ranked(nlp, x, ctx.constraints, ctx.equalities))
    extra: dict = {"constraint_points_added": int(nlp.extra_s.size), "cost_on_samples": float(on_samples)}
    if nlp.extra_s.size:  # a warm start from this Result starts with them (see solve's x0)
        extra["constraint_points"] = [float(s) for s in nlp.extra_s]
    gap = abs(on_samples - cost) / max(abs(cost), 1e-12)
    if gap > COST_GAP:
        extra["cost_warning"] = (
            f"the cost on the {nlp.problem.samples} samples ({on_samples:.6g}) differs from the cost on "
            f"the dense grid ({cost:.6g}) by {100 * gap:.3g} %: raise samples (or lower terms)"
        )
        message = f"{message}; warning: {extra['cost_warning']}"
    initial_cost = float(sum(dense_costs(nlp, ctx.costs, ctx.guess).values()))
    extra.update(_extra(problem, nlp, ctx.constraints))
    return Result(
        robot=problem.robot.source or problem.robot.name,
        joints=problem.robot.joints,
        trajectory=nlp.trajectory(x),
        cost=cost,
        initial_cost=initial_cost,
        success=status == Status.SUCCESS,
        status=status,
        message=message,
        method=ctx.options.method,
        nit=int(outcome.nit),
        nfev=int(outcome.nfev),
        solve_time_s=timing.elapsed_s,
        x=x,
        t=smp.t,
        q=smp.q,
        qd=smp.qd,
        qdd=smp.qdd,
        tau=smp.tau,
        cost_terms=cost_terms,
        margins=worst,
        extra=extra,
        cost_terms_unweighted=unweighted,
        cost_weights=weights,
    )


def _extra(problem: Problem, nlp: NLP, constraints: list) -> dict:
    """What the replay/plot tools and the user need besides the trajectory (see planner.viz.overlays)."""
    extra: dict = {"limits": {k: getattr(problem, k) for k in LIMIT_FIELDS}}
    extra["tolerances"] = {c.name: c.tolerance for c in constraints}
    if problem.fixed_base:
        extra["fixed_base"] = True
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
