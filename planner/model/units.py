"""Units of a joint's quantities and of each constraint kind's margin: one table for every message.

A revolute joint's q, qd, qdd, qddd and torque are in [rad], [rad/s], [rad/s^2], [rad/s^3] and
[N m]; a prismatic one's in [m], [m/s], [m/s^2], [m/s^3] and [N]. ``Result.margins`` keeps a joint
bound's prismatic joints under ``name[prismatic]`` (:data:`PRISMATIC_TAG`), so one margin never
mixes the two; :func:`margin_unit` reads a margin's unit off its key.
"""

from __future__ import annotations

JOINT_UNITS = {  # quantity: (revolute joint's unit, prismatic joint's)
    "q": ("rad", "m"),
    "qd": ("rad/s", "m/s"),
    "qdd": ("rad/s^2", "m/s^2"),
    "qddd": ("rad/s^3", "m/s^3"),
    "tau": ("N m", "N"),
}
BOUND_QUANTITY = {  # each joint bound kind's quantity
    "position_limits": "q",
    "state_box": "q",
    "velocity_limits": "qd",
    "acceleration_limits": "qdd",
    "jerk_limits": "qddd",
    "torque_limits": "tau",
}
OTHER_MARGIN_UNITS = {
    "obstacles": "m",
    "self_collision": "m",
    "goal_position": "m",
    "goal_orientation": "rad",
    "via_joints": "rad",
    "via_position": "m",
    "via_orientation": "rad",
}
PRISMATIC_TAG = "prismatic"  # Result.margins key of a joint bound's prismatic joints: name[prismatic]


def quantity_unit(quantity: str, prismatic: bool = False) -> str:
    """Unit of a joint's q, qd, qdd, qddd or tau: [rad], ..., [N m]; [m], ..., [N] if it slides."""
    units = JOINT_UNITS.get(quantity)
    return "" if units is None else units[int(bool(prismatic))]


def margin_kind(key: str) -> str:
    """The constraint kind of a ``Result.margins`` key: the name before any "[...]" tag."""
    return key.partition("[")[0]


def margin_unit(key: str) -> str:
    """Unit of the margin under ``key`` (``velocity_limits`` rad/s, ``velocity_limits[prismatic]`` m/s)."""
    kind = margin_kind(key)
    if kind in BOUND_QUANTITY:
        return quantity_unit(BOUND_QUANTITY[kind], key == f"{kind}[{PRISMATIC_TAG}]")
    return OTHER_MARGIN_UNITS.get(kind, "")
