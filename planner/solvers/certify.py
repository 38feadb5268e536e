"""Certification on the check grid (the one dense check, shared with mismatch) and refinement.

Inequality constraints are enforced at the samples, then checked on a grid
``check_factor`` x denser completed by every constraint's local worst instants between
its points (:mod:`planner.nlp.extrema`), all evaluated from the closed form: a margin
reported here is the worst value of the continuous trajectory, not of a grid. Where
the check finds a violation between samples, those instants join the constraint
points and the solve resumes (:func:`refined`, ``refine`` rounds at most).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.model.result import Status
from planner.nlp.extrema import check_points
from planner.nlp.path import PathConstraint
from planner.nlp.program import NLP, Samples
from planner.solvers.common import Objective, needs_dynamics
from planner.solvers.outcome import Options, Outcome, Round, SolveContext

Backend = Callable[[Round, np.ndarray, Options], Outcome]


@dataclass(frozen=True)
class Violation:
    """One constraint violated beyond its tolerance on the dense (or events) grid.

    ``amount`` is the worst violation in the constraint's unit ([rad], [N m], [m], ...),
    ``severity`` it relative to the constraint's scale (to rank them), ``text`` one line.
    """

    name: str
    amount: float
    severity: float
    text: str


def check_samples(nlp: NLP, x: np.ndarray, constraints: list) -> Samples:
    """Samples at x on the dense grid plus every constraint's local worst instants between its points.

    Remembered per x on the NLP (the assembly asks for violations and margins at one x).
    """
    dynamics = needs_dynamics(constraints)
    x = np.asarray(x, dtype=float)
    key = (x.tobytes(), dynamics, tuple(id(c) for c in constraints))
    if nlp.check_memo is not None and nlp.check_memo[0] == key:
        return nlp.check_memo[1]
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=dynamics)
    extra = check_points(nlp, x, constraints, dense)
    out = dense if extra.size == 0 else nlp.evaluate_at(x, np.union1d(dense.s, extra), dynamics)
    nlp.check_memo = (key, out)
    return out


def violations(nlp: NLP, x: np.ndarray, constraints: list, equalities: list = ()) -> list[Violation]:
    """Every constraint violated beyond tolerance at x, in constraint order, then the equalities.

    The dense check: inequality constraints on the check grid (:func:`check_samples`),
    equalities at their instants.
    """
    out = []
    dense = check_samples(nlp, x, constraints) if constraints else None
    for c in constraints:
        worst = c.worst(dense)
        if worst < -c.tolerance:
            out.append(Violation(c.name, -worst, c.severity(dense), c.describe(dense)))
    if equalities:
        events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
        for e in equalities:
            err = float(e.errors(events).max())
            if err > e.tolerance:
                out.append(Violation(e.name, err, err / (0.01 if e.unit == "m" else 0.1), e.describe(events)))
    return out


def ranked(nlp: NLP, x: np.ndarray, constraints: list, equalities: list = ()) -> list[Violation]:
    """:func:`violations`, worst first (by severity)."""
    return sorted(violations(nlp, x, constraints, equalities), key=lambda v: -v.severity)


def margins(nlp: NLP, x: np.ndarray, constraints: list, equalities: list = ()) -> dict[str, float]:
    """Worst margin of every constraint on the check grid (a joint bound's prismatic joints apart,
    see SampleBounds.worst_by_key); an equality's is minus its largest error."""
    dense = check_samples(nlp, x, constraints) if constraints else None
    out = {key: value for c in constraints for key, value in c.worst_by_key(dense).items()}
    if equalities:
        events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
        for e in equalities:  # [m] or [rad]
            out[e.name] = -float(e.errors(events).max())
    return out


def bisected(points: np.ndarray, worst: np.ndarray, window: float, finest: float) -> np.ndarray:
    """Midpoints of the intervals between constraint ``points`` within ``window`` of a ``worst`` instant.

    A motion that slides along an obstacle (or a limit) over a stretch bulges between
    constraint points by about d'' h^2 / 8 (h their spacing), and adding the worst instants
    alone lets the next round's bulge move to the next gap. Halving every interval near
    the violation, down to ``finest``, shrinks it 4x per round (a 2-link arm sliding past a
    sphere: 2e-4 m left after 10 rounds without, certified in 6 with).
    """
    if worst.size == 0 or points.size < 2:
        return np.empty(0)
    mids = 0.5 * (points[:-1] + points[1:])
    near = np.abs(mids[:, None] - worst[None, :]).min(axis=1) <= window
    return mids[near & (np.diff(points) > 2.0 * finest)]


def added_points(nlp: NLP, dense: Samples, constraints: list) -> np.ndarray:
    """Where the next round adds constraint points after the dense check ``dense`` of ``nlp``'s plan.

    The grid points within one sample interval of each local worst violation, and the
    midpoints :func:`bisected` adds near the worst instants; none ``nlp`` already has.
    """
    problem = nlp.problem
    window = 1.0 / (problem.samples - 1)  # one sample interval either side
    found = [c.violation_points(dense, window) for c in constraints]
    worst = np.concatenate([c.worst_instants(dense) for c in constraints])
    known = np.union1d(nlp.grid, np.concatenate([nlp.extra_s, *found]))
    finest = 1.0 / (16 * (problem.samples - 1) * problem.check_factor)  # 1/16 of the check grid's
    found.append(bisected(known, worst, 0.5 * window, finest))
    return np.setdiff1d(np.concatenate(found), nlp.extra_s)


def idle_dynamics(c: PathConstraint, rows: Samples, sticky: np.ndarray) -> bool:
    """True for a screened (torque) bound whose every row is far from it at the round's start.

    A working-set back-end (sqp) is handed every row, and torque rows need the RNEA
    derivatives at every constraint point (the README ur5 problem: 559 points, 458 of them
    added for the velocity limits, its torques 15.6 N m inside theirs). Such a bound sits
    the round out (none of its rows near the bound, ``screen``, and no column ever violated);
    the dense check after the round reads it, and if the round broke it, the round is
    discarded and the next one has its rows (the same rule as the screened back-ends').
    """
    return c.screened and c.needs_dynamics and not sticky.any() and not c.screen(rows).any()


def refined(
    nlp: NLP, ctx: SolveContext, x: np.ndarray, backend: Backend, screened: bool = True
) -> tuple[Outcome, NLP]:
    """Solve, check on the dense grid, add the points around what fails, repeat.

    Each round screens the solver rows of torque and distance constraints at its
    starting point (rows near their bound only, see ``screen``, plus every row of a
    column violated in an earlier round); kinematic limits keep every row (cheap,
    and they stop a degenerate cost from carrying the motion far in one round);
    after it, the dense check reads every row, and the grid points within one sample
    interval of each local worst violation join the constraint points for the next
    round. Returns the last outcome (its nit/nfev summed over the rounds) and the NLP
    with the points added. ``screened=False`` hands the back-end every row (sqp: its
    working set screens them, exactly) but those of an idle torque bound (:func:`idle_dynamics`).
    """
    constraints = ctx.constraints
    dynamics = needs_dynamics(constraints)
    objective = Objective(nlp, ctx.costs, ctx.scale)
    nit = nfev = 0
    sticky = [np.zeros(c.columns, dtype=bool) for c in constraints]  # columns once violated
    start = x
    for round_ in range(ctx.options.refine + 1):
        objective.nlp = nlp
        rows = None  # the round's starting rows: what screening (and idle_dynamics) reads
        if constraints:
            rows = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=dynamics)
        active = [
            c.screen(rows) | k[None, :] if c.screened and screened else None  # None: every row
            for c, k in zip(constraints, sticky, strict=True)
        ]
        kept, handed = constraints, active
        if not screened:  # a working-set back-end: every row, but of torque bounds far from theirs
            idle = [idle_dynamics(c, rows, k) for c, k in zip(constraints, sticky, strict=True)]
            kept = [c for c, out in zip(constraints, idle, strict=True) if not out]
            handed = [None] * len(kept)
            active = [c.screen(rows) if out else None for c, out in zip(constraints, idle, strict=True)]
        res = backend(Round(nlp, objective, kept, ctx.equalities, handed, ctx), x, ctx.options)
        nit, nfev = nit + res.nit, nfev + res.nfev
        x = np.asarray(res.x, dtype=float)
        # An iteration limit ends a round, not the exchange: its point (for sqp the best
        # sample-feasible iterate, if it found one) still gets the dense check and, if
        # that fails, the next round (maxiter is per round). Any other failure ends here.
        if res.status not in (Status.SUCCESS, Status.MAX_ITERATIONS):
            break
        dense = check_samples(nlp, x, constraints) if constraints else None
        if round_ == ctx.options.refine or all(c.worst(dense) >= -c.tolerance for c in constraints):
            break  # certified, or no round left to use new points in
        # A column violated once keeps all its rows from now on: a degenerate cost (wrists
        # with no inertia) would otherwise carry the motion past rows screened out anew.
        # If the round violated a column the solver never saw, its end point may be far
        # off (wild wrists) and a bad start for the back-end: the next round starts where this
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
        points = added_points(nlp, dense, constraints)
        if points.size:
            nlp = nlp.with_extra_points(points)
        start = x
    res.nit, res.nfev = nit, nfev
    return res, nlp
