"""When the sqp core stops short of its tolerances: a violation it cannot remove, or one that stalls.

Both end a run with a status the caller can act on instead of burning the iteration
limit: "success" at the acceptable level (as IPOPT's), or "infeasible" (the caller's
phase 1 then minimises the violation of every constraint and says which cannot be met).
"""

from __future__ import annotations

ACCEPTABLE_FEASIBILITY, ACCEPTABLE_DECREASE = 10.0, 1e-6  # see acceptable
STALL_WINDOW, STALL_DECREASE = 50, 0.01  # see stalled
STALL_FLOOR = 1e-3  # ... of a violation at least this large (scaled rows: of the bound's size)
STALLED = (
    f"the worst violation (over {STALL_FLOOR:g} of its bound) fell by less than {STALL_DECREASE:.0%} "
    f"over {STALL_WINDOW} iterations (a local minimum of it)"
)
ACCEPTABLE = "converged to the accuracy of the evaluation: no step reduces a violation this small"


def stalled(history: list[tuple[int, float, float, float]], feas_tol: float) -> bool:
    """Whether the worst violation fell by less than STALL_DECREASE over the last STALL_WINDOW iterations.

    Steps that each still reduce the linearised violation a little never trip the
    "no step reduces it" test: bravo7 with torque limits below its gravity torque crept
    from 0.2683 to 0.2654 of a limit over 360 iterations (70 s) before it; phase 1 decides
    next. Halving a violation at this rate would take over 3000 iterations. Only a violation
    above STALL_FLOOR of its bound: an exact-penalty method may hover at small violations while
    it lowers the cost (ur5, half its effort limits, free final time: 1e-6 to 4e-5 while the
    cost fell, converged after 304 iterations; without the floor it ended "failed").
    """
    if len(history) <= STALL_WINDOW:
        return False
    window = [h[2] for h in history[-STALL_WINDOW - 1 :]]
    return min(window) > max(feas_tol, STALL_FLOOR) and window[-1] > (1.0 - STALL_DECREASE) * window[0]


def acceptable(theta: float, f: float, gd: float, dHd: float, feas_tol: float) -> bool:
    """Whether a point no step improves is converged as far as rounding lets the rows be evaluated.

    Whitened directions amplified up to 1e8 (planner.nlp.coordinates) carry about 1e-8
    relative rounding into the rows: a violation that small can be beyond every step (the
    minimum-time arm at K = 12 ended 4.4e-8 over, 10x its tolerance and within the dense
    check's, and returned an earlier point 3 % slower). The same when no step reduces the
    violation (elsewhere "infeasible"): panda with the state box stopped 3e-8 over, where
    the rows next to a fixed end have Jacobians of 1e-5, and returned the cubic guess,
    1772 instead of 1218 (since the elastic variable is scaled for the QP solvers,
    planner.solvers.qp_subproblem, it converges). Acceptable (as IPOPT's acceptable
    level): within ACCEPTABLE_FEASIBILITY x feas_tol (the dense check's tolerance) and a
    model decrease of the cost below ACCEPTABLE_DECREASE relative to 1 + |f|.
    """
    small = abs(gd) + 0.5 * abs(dHd) <= ACCEPTABLE_DECREASE * (1.0 + abs(f))
    return theta <= ACCEPTABLE_FEASIBILITY * feas_tol and small
