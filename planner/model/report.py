"""What a person reads about a Result: the human summary and a short repr.

The summary gives the cost with its unit (effort: N^2 m^2 s) and each term, weighted
and unweighted, then one line per constraint kind: met (with the margin to spare, or
"active" when it is at its bound within tolerance) or violated by how much. A margin
of -1e-14 is round-off at an active bound and shows as met, never as a negative number.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from planner.model.objective import COST_UNITS
from planner.model.units import margin_kind, margin_unit

if TYPE_CHECKING:
    from planner.model.result import Result

EQUALITIES = ("goal_position", "goal_orientation", "via_joints", "via_position", "via_orientation")
DEFAULT_TOLERANCE = 1e-6  # the dense check's default tolerance, in the margin's unit


def _g(value: float) -> str:
    return f"{value:.4g}"


def cost_lines(result: Result) -> list[str]:
    """The cost, with its unit when one unweighted term makes it, and one line per term."""
    weights = result.cost_weights or {name: 1.0 for name in result.cost_terms}
    raw = result.cost_terms_unweighted or dict(result.cost_terms)
    unit = ""
    if len(raw) == 1 and next(iter(weights.values()), 1.0) == 1.0:
        unit = f" {COST_UNITS.get(next(iter(raw)), '')}".rstrip()
    guess = f" (initial guess {_g(result.initial_cost)}{unit})" if np.isfinite(result.initial_cost) else ""
    lines = [f"cost {_g(result.cost)}{unit}{guess}, tf {_g(result.tf)} s"]
    if len(raw) > 1 or any(w != 1.0 for w in weights.values()):
        for name, value in raw.items():
            u = f" {COST_UNITS[name]}" if name in COST_UNITS else ""
            w = weights.get(name, 1.0)
            lines.append(
                f"  {name:<10} {_g(value)}{u} x weight {_g(w)} = {_g(result.cost_terms.get(name, w * value))}"
            )
    return lines


def margin_state(name: str, margin: float, tolerance: float | None = None) -> tuple[str, str]:
    """("met" | "violated", detail) of one constraint kind's worst margin."""
    base, unit = margin_kind(name), margin_unit(name)
    tol = DEFAULT_TOLERANCE if tolerance is None else tolerance
    u = f" {unit}" if unit else ""
    if not np.isfinite(margin):
        return "met", "unbounded"
    if base in EQUALITIES:  # margin = minus the largest error
        error = max(-margin, 0.0)
        if error <= tol:
            return "met", f"reached (error below {tol:g}{u})"
        return "violated", f"misses by {_g(error)}{u}"
    if margin < -tol:
        return "violated", f"by {_g(-margin)}{u}"
    if margin <= tol:
        return "met", "active (at its bound)"
    return "met", f"{_g(margin)}{u} to spare"


def constraint_lines(result: Result) -> list[str]:
    """One line per constraint kind, aligned: name, met/violated, margin."""
    if not result.margins:
        return []
    tolerances = result.extra.get("tolerances", {}) if isinstance(result.extra, Mapping) else {}
    width = max(len("constraint"), *(len(n) for n in result.margins))
    lines = [f"{'constraint':<{width}}  state     worst margin"]
    for name, margin in result.margins.items():
        tolerance = tolerances.get(name, tolerances.get(margin_kind(name)))  # name[prismatic]: its kind's
        state, detail = margin_state(name, float(margin), tolerance)
        lines.append(f"{name:<{width}}  {state:<8}  {detail}")
    return lines


def summary(result: Result) -> str:
    """The human summary of ``fourier-plan plan`` (a few lines)."""
    lines = [
        f"robot {result.robot}, {len(result.joints)} joints ({', '.join(result.joints)})",
        f"status {result.status} ({result.message})",
        *cost_lines(result),
        f"method {result.method}, {result.nit} iterations, {result.nfev} evaluations, "
        f"{result.solve_time_s * 1e3:.1f} ms",
        *constraint_lines(result),
    ]
    if result.cost_by_terms:  # solve(terms="auto")
        lines.append("terms=auto:  K          J  status                time [s]")
        lines += [f"            {r.terms:2d} {r.cost:10.6g}  {r.status:<20s} {r.solve_time_s:9.3f}"
                  for r in result.cost_by_terms]  # fmt: skip
    if result.starts:  # solve(starts=N)
        ok = sum(1 for s in result.starts if s.status == "success")
        spread = result.starts_spread
        lines.append(f"starts: {ok} of {len(result.starts)} succeeded, cost spread {spread:.6g}")
    return "\n".join(lines)


def short_repr(result: Result) -> str:
    """A few lines: status, cost, tf, joints, solve time (no arrays)."""
    return (
        f"Result(status={str(result.status)!r}, cost={_g(result.cost)}, tf={_g(result.tf)} s,\n"
        f"       robot={result.robot!r}, joints={len(result.joints)} ({', '.join(result.joints)}),\n"
        f"       method={result.method!r}, nit={result.nit}, solve_time={result.solve_time_s * 1e3:.1f} ms)"
    )
