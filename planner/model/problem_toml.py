"""Problem files: one TOML (or JSON) document holds a whole planning problem.

The document's keys match :class:`planner.Problem`'s fields, with tables ``[limits]``,
``[costs]``, ``[[obstacles]]``, ``[goal]``, ``[[via]]`` and ``[solver]``; the format and
every key are in docs/problem-files.md, examples in examples/problems/.

Every error is one line naming the key path (``limits.velocity``), the value found
and what is allowed; an unknown key gets the closest valid one suggested.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from planner.exceptions import InvalidInputError
from planner.model.objective import ALIASES
from planner.model.problem_values import (
    bad,
    boolean,
    check_keys,
    is_number,
    number,
    numbers,
    show,
    string,
    whole,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

LIMIT_KEYS = {
    "position": ("position_limits", "", False),
    "torque": ("torque_limits", "N m", False),
    "velocity": ("velocity_limits", "rad/s", True),
    "accel": ("accel_limits", "rad/s^2", True),
    "jerk": ("jerk_limits", "rad/s^3", True),
}
COST_KEYS = ("effort", "energy", "jerk", "accel", "time", "posture", "terminal")
SOLVER_KEYS = {"maxiter": "whole", "tol": "positive", "refine": "count", "resample": "count"}
GOAL_KEYS = ("frame", "position", "rpy")
VIA_KEYS = ("time", "q", "position", "frame")
JOINT_VECTORS = ("q0", "qf", "qd0", "qdf", "qdd0", "qddf", "posture", "terminal_q", "terminal_qd")
TOP_KEYS = (
    "robot", "joints", "fixed_base", "degrees", *JOINT_VECTORS, "t0", "tf", "tf_max", "tf_min",
    "terms", "max_terms", "terms_tol", "samples", "check_factor", "state_box", "weights",
    "accel_weight", "time_weight", "posture_weight", "method", "limits", "costs", "obstacles",
    "clearance", "self_collision", "goal", "via", "solver",
)  # fmt: skip
DEG = math.pi / 180.0


@dataclass
class ProblemSpec:
    """A parsed problem document: the robot to load, Problem keyword arguments, solver options.

    ``fields`` are in SI units (radians) whatever ``degrees`` said, so command-line
    overrides (converted by their own ``--degrees``) can replace entries one by one.
    """

    robot: str
    joints: list[str] | None = None
    fields: dict[str, Any] = field(default_factory=dict)
    solver: dict[str, Any] = field(default_factory=dict)
    source: str = "problem file"
    loaded: Any = field(default=None, repr=False)  # the robot parsing loaded, reused by build()

    def build(self, overrides: Mapping[str, Any] | None = None, robot=None):
        """The validated Problem; ``overrides`` (Problem keyword arguments) replace the file's."""
        import robots
        from planner.model.problem import Problem

        fields = dict(self.fields)
        overrides = dict(overrides or {})
        if "tf" in overrides and "tf_range" not in overrides:
            fields.pop("tf_range", None)
        if "tf_range" in overrides and "tf" not in overrides:
            fields.pop("tf", None)
        costs = dict(fields.get("costs") or {})
        for alias in (a for a, (key, _) in ALIASES.items() if a in overrides and key in costs):
            costs[ALIASES[alias][0]] = overrides.pop(alias)  # --accel-weight replaces costs.accel
            fields.pop(alias, None)
        fields.update({"costs": costs} if costs else {}, **overrides)
        try:
            robot = robot or self.loaded or robots.load(self.robot, joints=self.joints)
            return Problem(robot, **fields)
        except InvalidInputError as exc:
            raise type(exc)(f"{self.source}: {exc}") from None


def read_problem_file(path: str | Path) -> ProblemSpec:
    """Parse a TOML problem file, or a JSON one (a saved ``Problem.save`` file or the TOML schema)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"problem file '{path}' does not exist")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"problem file '{path}' cannot be read: {exc}") from None
    if path.suffix.lower() == ".json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidInputError(f"problem file '{path}' is not valid JSON: {exc}") from None
    else:
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InvalidInputError(f"problem file '{path}' is not valid TOML: {exc}") from None
    return parse_problem(doc, source=str(path))


def parse_problem(
    doc: object, source: str = "problem file", robot_loader: Callable | None = None
) -> ProblemSpec:
    """Check a problem document (a dict, as TOML or JSON parse it) and convert it to SI units.

    The robot is loaded to know its joints (vector lengths); errors are InvalidInputError
    with one line naming the key path, the value and what is allowed.
    """
    try:
        return _parse(doc, source, robot_loader)
    except InvalidInputError as exc:
        raise type(exc)(f"{source}: {exc}") from None


def _parse(doc: object, source: str, robot_loader: Callable | None) -> ProblemSpec:
    import robots

    if not isinstance(doc, Mapping):
        raise InvalidInputError(f"the document must be a table of keys, got {show(doc)}")
    check_keys(doc, TOP_KEYS, "")
    if "robot" not in doc:
        raise InvalidInputError("missing key 'robot' (a URDF path, 'two-link' or an example-robot-data name)")
    spec = ProblemSpec(string(doc["robot"], "robot", "a robot name or URDF path"), source=source)
    if "joints" in doc:
        joints = doc["joints"]
        if not isinstance(joints, list) or not joints or not all(isinstance(j, str) and j for j in joints):
            raise bad("joints", joints, "a list of joint names")
        spec.joints = list(joints)
    degrees = boolean(doc.get("degrees", False), "degrees")
    f = spec.fields
    if "fixed_base" in doc:
        f["fixed_base"] = boolean(doc["fixed_base"], "fixed_base")
    load = robot_loader or robots.load
    robot = spec.loaded = load(spec.robot, joints=spec.joints)
    n, names = robot.n, robot.joints
    scale = DEG if degrees else 1.0
    unit = "deg" if degrees else "rad"
    per_joint = f"{n} numbers, one per joint ({', '.join(names)})"
    for key in JOINT_VECTORS:
        if key in doc:
            u = {"qd": "/s", "qdd": "/s^2"}.get(key.rstrip("0f").replace("terminal_", ""), "")
            values = numbers(doc[key], key, n, f"a list of {per_joint} [{unit}{u}]")
            f[key] = [v * scale for v in values]
    if "q0" not in f:
        raise InvalidInputError("missing key 'q0' (initial joint positions)")
    if "t0" in doc:
        f["t0"] = number(doc["t0"], "t0", unit="s")
    if "tf" in doc and "tf_max" in doc:
        raise InvalidInputError("give tf (a fixed final time) or tf_max (a free one), not both")
    if "tf" in doc:
        f["tf"] = number(doc["tf"], "tf", lo=0.0, strict=True, unit="s")
    if "tf_max" in doc:
        hi = number(doc["tf_max"], "tf_max", lo=0.0, strict=True, unit="s")
        lo = number(doc.get("tf_min", 0.01), "tf_min", lo=0.0, strict=True, unit="s")
        if lo > hi:
            raise bad("tf_min", lo, f"<= tf_max = {hi:g} [s]")
        f["tf_range"] = (lo, hi)
    elif "tf_min" in doc:
        raise InvalidInputError("tf_min needs tf_max (a free final time)")
    _terms(doc, f, spec.solver)
    if "samples" in doc:
        f["samples"] = whole(doc["samples"], "samples", 3, odd=True)
    if "check_factor" in doc:
        f["check_factor"] = whole(doc["check_factor"], "check_factor", 1)
    if "state_box" in doc:
        f["state_box"] = boolean(doc["state_box"], "state_box")
    if "weights" in doc:
        w = numbers(doc["weights"], "weights", n, f"a list of {per_joint}, each >= 0")
        if any(v < 0 for v in w):
            raise bad("weights", doc["weights"], f"a list of {per_joint}, each >= 0")
        f["weights"] = w
    for key in ("accel_weight", "time_weight", "posture_weight"):
        if key in doc:
            f[key] = number(doc[key], key, lo=0.0)
    if "clearance" in doc:
        f["clearance"] = number(doc["clearance"], "clearance", lo=0.0, unit="m")
    if "method" in doc:
        spec.solver["method"] = string(doc["method"], "method", 'a solver name such as "sqp"')
    _limits(doc, f, n, per_joint, degrees)
    _costs(doc, f)
    _geometry(doc, f)
    _goal(doc, f, n, scale, per_joint, unit)
    _solver(doc, spec.solver)
    return spec


def _terms(doc: Mapping, f: dict, solver: dict) -> None:
    """terms = K, or "auto" (solver options; the Problem starts at K = 1) with max_terms, terms_tol."""
    auto = doc.get("terms") == "auto"
    v = doc.get("terms", 2)
    if not auto and (not isinstance(v, int) or isinstance(v, bool) or v < 0):
        raise bad("terms", v, 'a whole number >= 0 or "auto"')
    for key in ("max_terms", "terms_tol"):
        if key in doc and not auto:
            raise InvalidInputError(f'{key} needs terms = "auto" (got terms = {show(v)})')
    if auto:
        f["terms"] = 1
        solver["terms"] = "auto"
        if "max_terms" in doc:
            solver["max_terms"] = whole(doc["max_terms"], "max_terms", 1)
        if "terms_tol" in doc:
            solver["terms_tol"] = number(doc["terms_tol"], "terms_tol", lo=0.0, unit="relative")
    elif "terms" in doc:
        f["terms"] = int(v)


def _table(doc: Mapping, key: str) -> Mapping:
    table = doc.get(key, {})
    if not isinstance(table, Mapping):
        raise bad(key, table, "a table ([" + key + "])")
    return table


def _limits(doc: Mapping, f: dict, n: int, per_joint: str, degrees: bool) -> None:
    table = _table(doc, "limits")
    check_keys(table, tuple(LIMIT_KEYS), "limits")
    for key, value in table.items():
        name, unit, angular = LIMIT_KEYS[key]
        path = f"limits.{key}"
        if key == "position":
            f[name] = boolean(value, path)
            continue
        u = unit.replace("rad", "deg") if degrees and angular else unit
        allowed = (
            f"true (URDF), false (none), a number > 0 [{u}] or a list of {per_joint}, each > 0 (inf: none)"
        )
        if isinstance(value, bool):
            f[name] = value
            continue
        values = [value] if is_number(value) else value
        if not isinstance(values, list) or len(values) not in {1, n} or not all(is_number(v) for v in values):
            raise bad(path, value, allowed)
        if any(math.isnan(v) or v <= 0 for v in values):
            raise bad(path, value, allowed)
        scaled = [v * (DEG if degrees and angular else 1.0) for v in values]
        f[name] = scaled[0] if is_number(value) else scaled


def _costs(doc: Mapping, f: dict) -> None:
    table = _table(doc, "costs")
    check_keys(table, COST_KEYS, "costs")
    costs = {key: number(value, f"costs.{key}", lo=0.0) for key, value in table.items()}
    if costs:
        f["costs"] = costs


def _geometry(doc: Mapping, f: dict) -> None:
    from planner.model.obstacles import obstacle_from_dict

    if "obstacles" in doc:
        items = doc["obstacles"]
        if not isinstance(items, list):
            raise bad("obstacles", items, "a list of obstacle tables ([[obstacles]])")
        obstacles = []
        for k, item in enumerate(items):
            try:
                obstacles.append(obstacle_from_dict(dict(item) if isinstance(item, Mapping) else item))
            except InvalidInputError as exc:
                raise InvalidInputError(f"obstacles[{k}]: {exc}") from None
        f["obstacles"] = obstacles
    if "self_collision" in doc:
        pairs = doc["self_collision"]
        ok = isinstance(pairs, list) and all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(s, str) and s for s in p) for p in pairs
        )
        if not ok:
            raise bad("self_collision", pairs, 'a list of link-name pairs, e.g. [["link_a", "link_b"]]')
        f["self_collision"] = [tuple(p) for p in pairs]


def _point(v: object, path: str, unit: str) -> list[float]:
    return numbers(v, path, 3, f"a list of 3 finite numbers [{unit}]")


def _goal(doc: Mapping, f: dict, n: int, scale: float, per_joint: str, unit: str) -> None:
    from planner.model.targets import FrameTarget, ViaPoint

    frame = None
    if "goal" in doc:
        goal = _table(doc, "goal")
        check_keys(goal, GOAL_KEYS, "goal")
        for key in ("frame", "position"):
            if key not in goal:
                raise InvalidInputError(f"missing key 'goal.{key}' (the goal needs frame and position)")
        frame = string(goal["frame"], "goal.frame", "a frame name of the robot")
        position = _point(goal["position"], "goal.position", "m")
        if "rpy" in goal:
            rpy = [v * scale for v in _point(goal["rpy"], "goal.rpy", unit)]
            f["goal"] = FrameTarget.from_rpy(frame, position, rpy)
        else:
            f["goal"] = FrameTarget(frame, position)
    if "via" in doc:
        vias = doc["via"]
        if not isinstance(vias, list):
            raise bad("via", vias, "a list of via-point tables ([[via]])")
        points = []
        for k, via in enumerate(vias):
            path = f"via[{k}]"
            if not isinstance(via, Mapping):
                raise bad(path, via, "a table with time and q, or time and position")
            check_keys(via, VIA_KEYS, path)
            if "time" not in via:
                raise InvalidInputError(f"missing key '{path}.time' [s]")
            t = number(via["time"], f"{path}.time", unit="s")
            if ("q" in via) == ("position" in via):
                raise InvalidInputError(f"{path} needs exactly one of q (joint values) or position [m]")
            if "q" in via:
                q = numbers(via["q"], f"{path}.q", n, f"a list of {per_joint} [{unit}]")
                points.append(ViaPoint(t, q=[v * scale for v in q]))
            else:
                name = via.get("frame", frame)
                if name is None:
                    raise InvalidInputError(f"missing key '{path}.frame' (or give [goal] a frame)")
                name = string(name, f"{path}.frame", "a frame name of the robot")
                target = FrameTarget(name, _point(via["position"], f"{path}.position", "m"))
                points.append(ViaPoint(t, target=target))
        f["via_points"] = points


def _solver(doc: Mapping, out: dict) -> None:
    table = _table(doc, "solver")
    check_keys(table, tuple(SOLVER_KEYS), "solver")
    for key, value in table.items():
        path, kind = f"solver.{key}", SOLVER_KEYS[key]
        if kind == "positive":
            out[key] = number(value, path, lo=0.0, strict=True)
        else:
            out[key] = whole(value, path, 1 if kind == "whole" else 0)
