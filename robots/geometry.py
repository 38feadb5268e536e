"""Where a robot's meshes come from, read on first use: planning most moves needs none of them.

Building the dynamics model from a URDF takes milliseconds; reading its meshes takes
the rest of a load (ur5 1.0 s, panda 1.4 s, z1 2.8 s with example-robot-data, almost all
of it the visual meshes). A :class:`~robots.model.Robot` keeps a source instead, and
builds its visual or collision model the first time one is asked for (replay and
plots want the visual one; obstacles and self-collision the collision one).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from planner.exceptions import RobotLoadError
from robots.urdf import quietly

KINDS = {"visual": pin.GeometryType.VISUAL, "collision": pin.GeometryType.COLLISION}


class GeometrySource:
    """Builds a full model's GeometryModel of a kind ("visual" or "collision"), or None if it has none."""

    def build(self, model: pin.Model, kind: str) -> pin.GeometryModel | None:
        raise NotImplementedError


@dataclass(frozen=True)
class UrdfGeometry(GeometrySource):
    """The geometry of a URDF file (``path``) or of URDF text (``xml``), meshes found in ``package_dirs``.

    With an ``srdf`` file, the collision model gets every pair of bodies but those the
    SRDF disables, as example-robot-data's loaders do. Meshes that cannot be found are
    a warning and no geometry of that kind (the robot is still planned).
    """

    path: str | None = None
    xml: str | None = None
    package_dirs: tuple[str, ...] = ()
    srdf: str | None = None

    def build(self, model: pin.Model, kind: str) -> pin.GeometryModel | None:
        gtype = KINDS[kind]
        if self.xml is not None:
            return pin.buildGeomFromUrdfString(model, self.xml, gtype)
        path = Path(str(self.path))
        dirs = list(self.package_dirs)
        try:
            geom = quietly(path, lambda: pin.buildGeomFromUrdf(model, str(path), gtype, package_dirs=dirs))
        except RobotLoadError as exc:  # meshes that cannot be found: plan without that geometry
            reason = str(exc).partition(": ")[2]
            warnings.warn(f"{path.name}: no {kind} geometry ({reason})", stacklevel=4)
            return None
        if kind == "collision" and self.srdf is not None and pin.WITH_COLLISION:
            geom.addAllCollisionPairs()
            pin.removeCollisionPairs(model, geom, self.srdf, False)
        return geom


@dataclass(frozen=True)
class BuiltGeometry(GeometrySource):
    """Geometry models already built (a loader that makes them with the model)."""

    visual: pin.GeometryModel | None = None
    collision: pin.GeometryModel | None = None

    def build(self, model: pin.Model, kind: str) -> pin.GeometryModel | None:
        return self.visual if kind == "visual" else self.collision


def reduced_geometry(
    full_model: pin.Model, geom: pin.GeometryModel, locked: list[int], reference
) -> pin.GeometryModel:
    """``geom`` (of ``full_model``) on the model with the joints ``locked`` held at ``reference``."""
    if not locked:
        return geom.copy()
    _, (reduced,) = pin.buildReducedModel(full_model, [geom], locked, reference)
    return reduced
