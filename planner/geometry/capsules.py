"""Capsules around the links of a robot without collision geometry, for obstacle distances [m]."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from robots import Robot

FALLBACK_RADIUS_M = 0.05  # radius of the capsules put around links without collision geometry


def fallback_capsules(robot: Robot, radius: float = FALLBACK_RADIUS_M) -> pin.GeometryModel:
    """Capsules of ``radius`` [m] between consecutive joint origins of the planned chain.

    Each moving joint gets one capsule per child joint (segment from its origin to
    the child's origin) or, for the last joints, one to its farthest attached frame
    (the end effector). Zero-length segments (coincident joint origins) are skipped.
    """
    import coal

    model = robot.model
    geom = pin.GeometryModel()
    z = np.array([0.0, 0.0, 1.0])
    for j in range(1, model.njoints):
        ends = [
            model.jointPlacements[c].translation for c in range(1, model.njoints) if model.parents[c] == j
        ]
        if not ends:
            frames = [f.placement.translation for f in model.frames if f.parentJoint == j]
            if frames:
                ends = [max(frames, key=np.linalg.norm)]
        for k, end in enumerate(ends):
            length = float(np.linalg.norm(end))
            if length < 1e-6:
                continue
            rotation = pin.Quaternion.FromTwoVectors(z, end / length).matrix()
            placement = pin.SE3(rotation, 0.5 * np.asarray(end))
            name = f"{model.names[j]}_capsule{k}"
            body = next((i for i, f in enumerate(model.frames) if f.parentJoint == j), 0)
            geom.addGeometryObject(pin.GeometryObject(name, j, body, placement, coal.Capsule(radius, length)))
    return geom
