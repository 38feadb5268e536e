"""Limits no trajectory of any form can keep: boundary velocities out of a bound, too fast a move.

Checked before any solve. A joint that starts on a bound (the state box spans q0 to qf,
so every joint does) moving out of it, or ends on one arriving from outside, leaves it
whatever happens in between (z1 with a state box and a qdf into the box's inside took
754 iterations, 21.6 s, to be found infeasible). A joint that must travel |qf - q0| in T = tf - t0 needs an
average speed |qf - q0| / T, so a velocity limit below it cannot be met (the mean
value theorem), whatever the basis, the terms or the solver; likewise between joint
via points. With an acceleration limit A and the boundary velocities v0, vf, the
farthest a joint can go in T is full acceleration then full braking (:func:`farthest`),
and |vf - v0| must not exceed A T. tiago_dual's torso (0.07 m/s) asked to rise
0.223 m in 2 s made the least-violation search stop after 12 iterations and blame
the head joint; this check names the torso at once and the final time that could do.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from planner.model.problem import Problem
from planner.model.units import quantity_unit
from planner.nlp.path import PathConstraint

DIGITS = 3  # significant digits of the figures quoted


def _unit(problem: Problem, joint: int, quantity: str) -> str:
    """Unit of ``quantity`` (q, qd, qdd) at ``joint``: [rad], [rad/s], ... or [m], [m/s], ... if it slides."""
    return quantity_unit(quantity, bool(problem.robot.prismatic[joint]))


def _g(value: float) -> str:
    return f"{value:.{DIGITS}g}"


def farthest(v0: float, vf: float, duration_s: float, accel: float) -> float:
    """The largest displacement in ``duration_s`` from speed v0 to vf with |qdd| <= accel.

    The speed is at most min(v0 + A t, vf + A (T - t)): full acceleration, then full
    braking, switching at t1 = (vf - v0 + A T) / (2 A). Needs |vf - v0| <= A T.
    """
    T, A = duration_s, accel
    t1 = (vf - v0 + A * T) / (2.0 * A)
    return v0 * t1 + 0.5 * A * t1**2 + vf * (T - t1) + 0.5 * A * (T - t1) ** 2


def _waypoints(problem: Problem) -> list[tuple[float, np.ndarray, str]]:
    """(time [s], joint values, label) the plan must pass, in time order; the end at the latest tf."""
    p = problem
    points = [(p.t0, np.asarray(p.q0, dtype=float), "the start")]
    vias = sorted((v for v in p.via_points if v.q is not None), key=lambda v: v.time)
    points += [(v.time, np.asarray(v.q, dtype=float), f"the via point at t = {_g(v.time)} s") for v in vias]
    if not p.free_final:
        tf = p.tf if p.tf_range is None else p.tf_range[1]
        points.append((tf, np.asarray(p.qf, dtype=float), "the end"))
    return points


def speed_limited(problem: Problem, tolerance: float = 0.0) -> str | None:
    """The first joint whose velocity limit is below the average speed between two fixed waypoints."""
    limits = np.asarray(problem.velocity_limits, dtype=float)
    if not np.isfinite(limits).any():
        return None
    points = _waypoints(problem)
    for (ta, qa, la), (tb, qb, lb) in pairwise(points):
        if not np.isfinite(tb):
            continue
        travel, duration = np.abs(qb - qa), tb - ta
        short = np.flatnonzero(travel > (limits + tolerance) * duration)
        if not short.size:
            continue
        j = int(short[np.argmax(travel[short] / limits[short])])
        u, us, name = _unit(problem, j, "q"), _unit(problem, j, "qd"), problem.robot.joints[j]
        hint = ""
        if lb == "the end" and la == "the start":
            needed = problem.t0 + float(np.max(travel[np.isfinite(limits)] / limits[np.isfinite(limits)]))
            hint = f"; a final time of at least {_g(needed)} s could"
        return (
            f"velocity_limits: joint {name} must move {_g(travel[j])} {u} from {la} to {lb} in "
            f"{_g(duration)} s ({_g(travel[j] / duration)} {us} on average), above its limit of "
            f"{_g(limits[j])} {us}: no trajectory can{hint}"
        )
    return None


def acceleration_limited(problem: Problem, tolerance: float = 0.0) -> str | None:
    """The first joint an acceleration limit keeps from covering the move in the fixed final time."""
    p = problem
    limits = np.asarray(p.accel_limits, dtype=float)
    if not np.isfinite(limits).any() or p.free_final or p.tf_range is not None:
        return None
    T = p.tf - p.t0
    travel = np.asarray(p.qf, dtype=float) - np.asarray(p.q0, dtype=float)
    qd0, qdf = np.asarray(p.qd0, dtype=float), np.asarray(p.qdf, dtype=float)
    for j in np.flatnonzero(np.isfinite(limits)):
        A, name = float(limits[j]) + tolerance, p.robot.joints[j]
        u, us, uss = _unit(p, j, "q"), _unit(p, j, "qd"), _unit(p, j, "qdd")
        if abs(qdf[j] - qd0[j]) > A * T:
            return (
                f"acceleration_limits: joint {name} must change speed by {_g(abs(qdf[j] - qd0[j]))} {us} "
                f"in {_g(T)} s, more than its limit of {_g(limits[j])} {uss} allows: no trajectory can"
            )
        reach = farthest(qd0[j], qdf[j], T, A) if travel[j] >= 0 else farthest(-qd0[j], -qdf[j], T, A)
        if abs(travel[j]) > reach:
            return (
                f"acceleration_limits: joint {name} must move {_g(abs(travel[j]))} {u} in {_g(T)} s, "
                f"farther than the {_g(reach)} {u} that full acceleration then full braking at its limit "
                f"of {_g(limits[j])} {uss} covers: no trajectory can; a longer final time could"
            )
    return None


def leaves_bounds(problem: Problem, name: str, tolerance: float = 0.0) -> str | None:
    """The first joint that starts on a bound moving out, or ends on one arriving from outside.

    ``name`` is "state_box" (the box spans q0 to qf: a boundary velocity must point into
    it) or "position_limits"; ``tolerance`` [rad/s] is the outward speed still left to the solver.
    """
    p = problem
    if p.free_final:
        return None
    q0, qf = np.asarray(p.q0, dtype=float), np.asarray(p.qf, dtype=float)
    if name == "state_box":
        lower, upper, what = np.minimum(q0, qf), np.maximum(q0, qf), "the box's"
    else:
        lower, upper, what = np.asarray(p.robot.lower), np.asarray(p.robot.upper), "its"
    ends = (("starts", q0, np.asarray(p.qd0, dtype=float), "qd0", 1.0, "moving out of"),
            ("ends", qf, np.asarray(p.qdf, dtype=float), "qdf", -1.0, "arriving from outside"))  # fmt: skip
    for verb, q, qd, label, sign, how in ends:
        for side, bound, out in (("lower", lower, -1.0), ("upper", upper, 1.0)):
            on = np.isclose(q, bound, rtol=0.0, atol=1e-12)
            bad = np.flatnonzero(on & (sign * out * qd > tolerance))
            if bad.size:
                j = int(bad[0])
                u, us = _unit(p, j, "q"), _unit(p, j, "qd")
                return (
                    f"{name}: joint {p.robot.joints[j]} {verb} on {what} {side} bound {_g(q[j])} {u} with "
                    f"{label} = {_g(qd[j])} {us}, {how} the bound: every trajectory leaves it"
                )
    return None


def impossible(problem: Problem, constraints: list[PathConstraint]) -> str | None:
    """Why no trajectory at all meets the problem's limits, or None (see the module docstring).

    Only the kinds among ``constraints`` (the problem's, planner.nlp.assembly) are checked, each
    with its dense-check tolerance: a move that needs a limit exceeded by less is left to the solver.
    """
    tolerances = {c.name: c.tolerance for c in constraints}
    checks = (
        ("state_box", lambda tol: leaves_bounds(problem, "state_box", tol)),
        ("position_limits", lambda tol: leaves_bounds(problem, "position_limits", tol)),
        ("velocity_limits", lambda tol: speed_limited(problem, tol)),
        ("acceleration_limits", lambda tol: acceleration_limited(problem, tol)),
    )
    for name, check in checks:
        if name in tolerances:
            text = check(tolerances[name])
            if text is not None:
                return text
    return None
