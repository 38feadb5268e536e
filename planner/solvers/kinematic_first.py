"""Torque limits by continuation: a cold sqp solve first plans without them, then adds them.

An effort-optimal motion reaches its optimum by lowering torques, but the way there from
the cubic guess often passes motions with higher torques than either end. With the torque
rows in from the start, the exact-penalty SQP restores their feasibility first and then
cannot leave the basin it restored it in. The README ur5 move with every torque limit at
99 % of the unlimited plan's peak: 3028.6 from the cubic (the unlimited plan costs
857.6); at 95 % and below "infeasible". Planned first without the torque limits and then
with them from that plan: 857.7 at 99 %, 859.1 at 95 %, 892.0 at 80 %, all "success".

So a cold solve (no ``x0``) of the default back-end with a torque bound runs in up to
two stages: the problem without its torque bounds (every other constraint, certified as
usual); if that plan keeps the torque bounds on the dense check it is the answer (their
multipliers are zero: it is a KKT point of the whole problem), else the whole problem
starts from it (with a fresh secant model and penalty: the first stage's, carried over,
took panda 281 iterations there instead of 106). If a stage does not succeed, the solve
runs as before, from the cubic guess with every constraint; a stage the time limit
stops ends the solve with its best point. If a stage ends "infeasible", phase 1 (least
violation of every constraint, from the cubic guess, then phase 2 from a feasible point if
it finds one) runs next, as after any solve that ends there, instead of the solve from the
cubic first (bravo7, velocity limits of 0.5 rad/s that a 1 rad move in 2 s cannot keep:
"infeasible" in 6.4 s instead of 37 s; in bench_torque_limits the solve from the cubic never
succeeded where the stages had ended "infeasible"). A warm start (``x0``, the next K of
terms="auto", a perturbed multi-start) keeps the basin it was given: no stages.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.model.result import Status
from planner.nlp.program import NLP
from planner.solvers.certify import Backend, refined, violations
from planner.solvers.outcome import Outcome, SolveContext

METHODS = frozenset({"sqp"})  # the back-ends staged (slsqp and trust-constr: the same problem, 2x their time)


def applies(ctx: SolveContext) -> bool:
    """Whether this solve is staged: cold (no x0), a staged back-end, a torque bound among its constraints."""
    return ctx.cold and ctx.options.method in METHODS and any(c.needs_dynamics for c in ctx.constraints)


def staged(
    nlp: NLP, ctx: SolveContext, backend: Backend, screened: bool
) -> tuple[Outcome | None, NLP, int, int]:
    """(outcome, NLP, iterations, evaluations) of the stages (module docstring); None: solve from the cubic.

    Shares ``ctx`` with the caller (the regulariser's weight, the warm model and the
    callback's iteration count carry on); after stages that did not succeed it is as it
    was, but for the iteration count, so the caller's solve from the cubic guess is the
    one it would have run.
    """
    kept = (ctx.warm, ctx.regulariser)
    kinematic = [c for c in ctx.constraints if not c.needs_dynamics]
    first = replace(ctx, constraints=kinematic)
    res, nlp_a = refined(nlp, first, ctx.guess, backend, screened)
    ctx.iterations, ctx.warm, ctx.regulariser = first.iterations, first.warm, first.regulariser
    nit, nfev = res.nit, res.nfev
    x = np.asarray(res.x, dtype=float)
    if res.status == Status.TIME_LIMIT:  # no time for more: the best point found, as it is
        return res, nlp_a, nit, nfev
    if res.status == Status.INFEASIBLE:  # the other constraints alone: phase 1 checks them all next
        return res, nlp_a, nit, nfev
    if res.status == Status.SUCCESS and not violations(nlp_a, x, kinematic, ctx.equalities):
        if not violations(nlp_a, x, ctx.constraints, ctx.equalities):
            return res, nlp_a, nit, nfev  # the torque bounds hold: a KKT point of the whole problem
        ctx.cold, ctx.warm = False, None  # the second stage starts from a plan: no approach stage
        final, nlp_b = refined(nlp, ctx, x, backend, screened)  # torque rows at the samples first
        ctx.cold = True
        nit, nfev = nit + final.nit, nfev + final.nfev
        if final.status in (Status.SUCCESS, Status.TIME_LIMIT, Status.INFEASIBLE):
            return final, nlp_b, nit, nfev  # infeasible: phase 1 next (its start is the cubic guess)
    ctx.warm, ctx.regulariser = kept
    return None, nlp, nit, nfev
