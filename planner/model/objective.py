"""What the performance index is made of (paper eq. 3): built-in term weights and user terms.

Model layer: plain, validated descriptions only; :mod:`planner.nlp.costs` turns them
into evaluable terms. ``Problem.costs`` maps a built-in term's name to its weight:

    effort    int sum_i w_i tau_i^2 dt        [N^2 m^2 s]  (w_i: Problem.weights)
    energy    int sum_i |tau_i qd_i| dt       [J]          (smoothed, see planner.nlp.costs)
    jerk      int sum_i qddd_i^2 dt           [rad^2/s^5]
    accel     int sum_i qdd_i^2 dt            [rad^2/s^3]  (alias: Problem.accel_weight)
    time      tf - t0                         [s]          (alias: Problem.time_weight)
    posture   |q(tf) - posture|^2             [rad^2]      (alias: Problem.posture_weight)
    terminal  |q(tf) - q_ref|^2 + |qd(tf) - qd_ref|^2      [rad^2 (+ rad^2/s^2)]

User terms are Python callables, vectorised over the samples: an :class:`IntegralCost`
``g(t, q, qd, qdd, tau)`` returning (N,) values integrated over the motion, a
:class:`TerminalCost` ``f(q_tf, qd_tf, tf)`` returning one number. Their gradients are
central finite differences in the callables' own arguments unless ``gradient`` is given.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from planner.exceptions import InvalidInputError

COST_UNITS = {
    "effort": "N^2 m^2 s",
    "energy": "J",
    "jerk": "rad^2/s^5",
    "accel": "rad^2/s^3",
    "time": "s",
    "posture": "rad^2",
    "terminal": "rad^2",
}
COST_NAMES = tuple(COST_UNITS)
DEFAULT_COSTS = {"effort": 1.0, "energy": 0.0, "jerk": 0.0, "accel": 0.0, "time": 0.0, "posture": 1.0}
DEFAULT_COSTS["terminal"] = 0.0
# Problem fields kept as aliases of Problem.costs entries, and their defaults.
ALIASES = {"accel_weight": ("accel", 0.0), "time_weight": ("time", 0.0), "posture_weight": ("posture", 1.0)}


def _weight(value: object, what: str) -> float:
    if isinstance(value, bool):
        raise InvalidInputError(f"{what} must be a number >= 0, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number >= 0, got {value!r}") from None
    if not (np.isfinite(v) and v >= 0):
        raise InvalidInputError(f"{what} must be a finite number >= 0, got {value!r}")
    return v


@dataclass(frozen=True)
class IntegralCost:
    """User term weight * int g(t, q, qd, qdd, tau) dt, g vectorised over the N samples.

    ``g`` gets t (N,) [s] and q, qd, qdd, tau (N, n) and returns (N,) values. Its
    optional ``gradient`` returns the partial derivatives (dg/dt (N,), dg/dq, dg/dqd,
    dg/dqdd, dg/dtau (each (N, n))); without it they are central finite differences.
    """

    g: Callable
    weight: float = 1.0
    name: str = "g"
    gradient: Callable | None = None
    unit: str = ""

    def __post_init__(self) -> None:
        _check_user_term(self, "g")


@dataclass(frozen=True)
class TerminalCost:
    """User term weight * f(q(tf), qd(tf), tf): q, qd (n,) [rad], [rad/s], tf [s] -> a number.

    The optional ``gradient`` returns (df/dq (n,), df/dqd (n,), df/dtf); without it,
    central finite differences.
    """

    f: Callable
    weight: float = 1.0
    name: str = "f"
    gradient: Callable | None = None
    unit: str = ""

    def __post_init__(self) -> None:
        _check_user_term(self, "f")


def _check_user_term(term: IntegralCost | TerminalCost, attr: str) -> None:
    kind = type(term).__name__
    if not callable(getattr(term, attr)):
        raise InvalidInputError(f"{kind}.{attr} must be a callable, got {getattr(term, attr)!r}")
    if term.gradient is not None and not callable(term.gradient):
        raise InvalidInputError(f"{kind}.gradient must be a callable or None, got {term.gradient!r}")
    if not isinstance(term.name, str) or not term.name:
        raise InvalidInputError(f"{kind}.name must be a non-empty string, got {term.name!r}")
    object.__setattr__(term, "weight", _weight(term.weight, f"{kind} '{term.name}' weight"))


def validate_costs(costs: Mapping[str, object] | None, aliases: Mapping[str, float]) -> dict[str, float]:
    """Check ``Problem.costs`` against the alias fields; returns the costs the user gave, as floats.

    ``aliases`` maps an alias field name (accel_weight, ...) to its value. A cost given in
    both places with different values is an error; the alias default means "not given".
    """
    if costs is None:
        costs = {}
    if not isinstance(costs, Mapping):
        raise InvalidInputError(
            f"costs must map term names to weights ({', '.join(COST_NAMES)}), got {costs!r}"
        )
    out: dict[str, float] = {}
    for key, value in costs.items():
        if key not in COST_UNITS:
            import difflib

            close = difflib.get_close_matches(str(key), COST_NAMES, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InvalidInputError(f"unknown cost term {key!r}{hint}; allowed: {', '.join(COST_NAMES)}")
        out[key] = _weight(value, f"costs.{key}")
    for field, (key, default) in ALIASES.items():
        alias = _weight(aliases[field], field)
        if key in out and alias != default and alias != out[key]:
            raise InvalidInputError(
                f"{field} = {alias:g} and costs.{key} = {out[key]:g} disagree; give the weight once"
            )
    return out


def check_problem_costs(problem) -> None:
    """Validate and convert a Problem's cost fields in place (costs, aliases, terminal refs, user terms)."""
    from planner._checks import vector

    aliases = {name: getattr(problem, name) for name in ALIASES}
    problem.costs = validate_costs(problem.costs, aliases)
    for name, (key, _) in ALIASES.items():  # keep the old fields in step with costs
        setattr(problem, name, problem.costs.get(key, _weight(aliases[name], name)))
    n, joints = problem.robot.n, problem.robot.joints
    for name in ("terminal_q", "terminal_qd"):
        value = getattr(problem, name)
        if value is not None:
            setattr(problem, name, vector(value, n, name, joints))
    custom = tuple(problem.custom_costs or ())
    for k, term in enumerate(custom):
        if not isinstance(term, (IntegralCost, TerminalCost)):
            raise InvalidInputError(
                f"custom_costs[{k}] must be a planner.IntegralCost or planner.TerminalCost, got {term!r}"
            )
    problem.custom_costs = custom
    weights = effective_weights(problem.costs, aliases={n: getattr(problem, n) for n in ALIASES})
    active = [w for k, w in weights.items() if k != "posture" or problem.posture is not None]
    if not any(w > 0 for w in active) and not any(t.weight > 0 for t in custom):
        raise InvalidInputError(
            f"every cost weight is 0 ({', '.join(f'{k} = {w:g}' for k, w in weights.items())}); "
            "give at least one term a weight > 0"
        )


def effective_weights(costs: Mapping[str, float], aliases: Mapping[str, float]) -> dict[str, float]:
    """Every built-in term's weight: ``costs`` first, then the alias fields, then the defaults."""
    weights = dict(DEFAULT_COSTS)
    for field, (key, _) in ALIASES.items():
        weights[key] = float(aliases[field])
    weights.update(costs)
    return weights
