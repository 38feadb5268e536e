"""Reading the problem file (schema in :mod:`planner.model.problem`): every key checked.

Values go through :class:`planner.model.document.Document`, so a damaged or hand-edited
file is refused with one line naming the file, the key and what is allowed. Keys left
out take the Problem's defaults; a key the schema does not know is refused (a typo would
otherwise be silently ignored).
"""

from __future__ import annotations

import numpy as np

from planner.exceptions import InvalidInputError
from planner.model.document import Document, is_number, shown
from planner.model.obstacles import read_obstacle
from planner.model.targets import FrameTarget, ViaPoint

WHAT = "problem file"
LIMITS = ("torque_limits", "velocity_limits", "accel_limits", "jerk_limits")
VECTORS = ("q0", "qf", "qd0", "qdf", "qdd0", "qddf", "weights", "posture", "terminal_q", "terminal_qd")
WHOLE = {"terms": 0, "samples": 3, "check_factor": 1}
SEARCH = ("max_terms", "terms_tol")  # with terms = "auto": solve() options, not Problem fields
NUMBERS = ("t0", "accel_weight", "time_weight", "clearance", "posture_weight")
FLAGS = ("state_box", "position_limits", "fixed_base")
KEYS = ("format", "version", "robot", "joints", "locked_configuration", "tf", "tf_range", "obstacles")
KEYS += ("self_collision", "goal", "via_points", "costs", *LIMITS, *VECTORS, *WHOLE, *NUMBERS, *FLAGS)
KEYS += SEARCH


def _target(doc: Document) -> FrameTarget:
    """A FrameTarget object: frame, position [m], rotation (3 x 3) or null."""
    frame = doc.text("frame")
    position = doc.array("position", (3,), " [m]")
    rotation = None
    if doc.raw("rotation", "", None) is not None:
        rotation = doc.array("rotation", (3, 3), " (a rotation matrix)")
    try:
        return FrameTarget(frame, position, rotation)
    except InvalidInputError as exc:
        raise doc.invalid(f"'{doc.prefix[:-1]}': {exc}") from None


def _limit(doc: Document, key: str, n: int, note: str) -> object:
    """true (the URDF's), false or null (none), one number or n numbers (null: none for a joint)."""
    value = doc.raw(key, "")
    if value is None or isinstance(value, bool):
        return value
    if is_number(value):
        return doc.number(key, above=0.0)
    return doc.array(key, (n,), note, null=np.inf)


def _pairs(doc: Document) -> list[tuple[str, str]]:
    out = []
    for k, pair in enumerate(doc.items("self_collision")):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(p, str) and p for p in pair)):
            raise doc.error(f"self_collision[{k}]", "two link names", shown(pair))
        out.append((pair[0], pair[1]))
    return out


def _vias(doc: Document, n: int, note: str) -> list[ViaPoint]:
    out = []
    for k, item in enumerate(doc.items("via_points")):
        via = doc.entry("via_points", k, item)
        time = via.number("time", unit=" [s]")
        q = via.array("q", (n,), note) if via.raw("q", "", None) is not None else None
        target = _target(via.section("target")) if via.raw("target", "", None) is not None else None
        try:
            out.append(ViaPoint(time, q=q, target=target))
        except InvalidInputError as exc:
            raise via.invalid(f"'via_points[{k}]': {exc}") from None
    return out


def read_robot(doc: Document) -> dict:
    """robots.load keyword arguments of a problem document: spec, joints, reference."""
    unknown = [k for k in doc.data if k not in KEYS]
    if unknown:
        raise doc.invalid(f"unknown key '{unknown[0]}'; allowed: {', '.join(KEYS)}")
    robot = {"spec": doc.text("robot"), "joints": None, "reference": None}
    if doc.raw("joints", "", None) is not None:
        robot["joints"] = list(doc.names("joints", "joint names"))
    if doc.raw("locked_configuration", "", None) is not None:
        robot["reference"] = doc.array("locked_configuration", (None,), " (the full model's configuration)")
    return robot


def read_problem(doc: Document, joints: tuple[str, ...]) -> dict:
    """Problem keyword arguments (all but the robot) of a problem document for ``joints``."""
    n, note = len(joints), f" (one per joint: {', '.join(joints)})"
    fields: dict = {}
    for key in VECTORS:
        if doc.raw(key, "", None) is not None:
            fields[key] = doc.array(key, (n,), note)
    if "q0" not in fields:
        doc.array("q0", (n,), note)  # absent or null: say what belongs there
    for key, minimum in WHOLE.items():
        if key == "terms" and doc.raw(key, "", None) == "auto":
            fields[key] = 1  # the search starts at K = 1 (read_search has its options)
        elif key in doc:
            detail = ' >= 0 or "auto"' if key == "terms" else ""
            fields[key] = doc.whole(key, minimum, detail=detail)
    for key in NUMBERS:
        if key in doc:
            fields[key] = doc.number(key)
    for key in FLAGS:
        if key in doc:
            fields[key] = doc.flag(key)
    if doc.raw("tf", "", None) is not None:
        fields["tf"] = doc.number("tf", above=0.0, unit=" [s]")
    if doc.raw("tf_range", "", None) is not None:
        fields["tf_range"] = tuple(doc.array("tf_range", (2,), " [s] (lo, hi; hi null: none)", null=np.inf))
    for key in LIMITS:
        if key in doc:
            fields[key] = _limit(doc, key, n, note)
    if "obstacles" in doc:
        items = doc.items("obstacles")
        fields["obstacles"] = [read_obstacle(doc.entry("obstacles", k, o)) for k, o in enumerate(items)]
    if "self_collision" in doc:
        fields["self_collision"] = _pairs(doc)
    if doc.raw("goal", "", None) is not None:
        fields["goal"] = _target(doc.section("goal"))
    if "via_points" in doc:
        fields["via_points"] = _vias(doc, n, note)
    if doc.raw("costs", "", None) is not None:
        fields["costs"] = doc.numbers("costs")
    return fields


def read_search(doc: Document) -> dict:
    """solve() options of a problem document: terms="auto" with max_terms / terms_tol, else {}.

    ``terms = "auto"`` (the paper's criterion: add terms until J stops improving) is a way
    to solve, not a field of the Problem: the Problem gets K = 1, where the search starts.
    """
    auto = doc.raw("terms", "", None) == "auto"
    given = [k for k in SEARCH if k in doc]
    if given and not auto:
        raise doc.invalid(
            f"'{given[0]}' needs terms = \"auto\" (got terms = {shown(doc.raw('terms', '', 2))})"
        )
    if not auto:
        return {}
    out: dict = {"terms": "auto"}
    if "max_terms" in doc:
        out["max_terms"] = doc.whole("max_terms", 1)
    if "terms_tol" in doc:
        out["terms_tol"] = doc.number("terms_tol", at_least=0.0, unit=" (relative)")
    return out
