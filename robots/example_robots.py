"""example-robot-data robots: the model as the package's loaders build it, the meshes on first use.

The package's loader (``example_robot_data.load``) reads the URDF, every visual and
collision mesh, then the SRDF (reference posture, rotor inertias and gear ratios as
armature, disabled collision pairs). For the loaders that are only data (a URDF, an
SRDF, a free-flyer flag: all but a few) :func:`load_parts` does the same steps with
the same Pinocchio calls, but leaves the meshes to :class:`robots.geometry.UrdfGeometry`,
read when replay, plots or collision checks ask for them: ur5 loads in milliseconds
instead of 1.0 s, z1 instead of 2.8 s. Loaders with code of their own (``__init__``
overridden) or an SDF model go through the package's loader, meshes and all.
``tests/robots/test_example_robots.py`` checks that both ways give equal models and
geometry.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from os.path import join
from pathlib import Path

import numpy as np
import pinocchio as pin

from robots.geometry import BuiltGeometry, GeometrySource, UrdfGeometry


def example_robot_names() -> list[str]:
    """Names example-robot-data can load (ur5, panda, kinova, z1, talos_arm, ...)."""
    import example_robot_data

    return sorted(example_robot_data.robots_loader.ROBOTS)


def has_floating_base(name: str) -> bool:
    """True for an example-robot-data robot whose loader adds a free-flyer root (legged, humanoid, ...)."""
    import example_robot_data

    loader = example_robot_data.robots_loader.ROBOTS.get(name)
    return bool(getattr(loader, "free_flyer", False))


@dataclass(frozen=True)
class ExampleParts:
    """What :func:`load_parts` gives: the full model, its reference posture, its meshes' source, its URDF."""

    model: pin.Model
    reference: np.ndarray
    geometry: GeometrySource
    urdf: str | None


def _data_only(cls: type) -> bool:
    """True for a loader class whose construction is the base class's (a URDF, no code of its own)."""
    from example_robot_data.utils import RobotLoader

    custom = any("__init__" in c.__dict__ or "addFreeFlyerJointLimits" in c.__dict__
                 for c in cls.__mro__ if c not in (RobotLoader, object))  # fmt: skip
    return not custom and bool(cls.urdf_filename) and not cls.sdf_filename


def load_parts(name: str) -> ExampleParts:
    """The robot ``name`` of example-robot-data (module docstring); the package's errors pass through."""
    from example_robot_data.robots_loader import ROBOTS

    cls = ROBOTS[name]
    if not _data_only(cls):
        return _full(name)
    from example_robot_data.utils import getModelPath, readParamsFromSrdf

    relative = join(cls.path, cls.urdf_subpath, cls.urdf_filename)
    model_path = cls.model_path if cls.model_path is not None else getModelPath(relative, False)
    urdf = join(model_path, relative)
    if cls.free_flyer:
        model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer(), False)
    else:
        model = pin.buildModelFromUrdf(urdf, False)
    srdf = None
    if cls.srdf_filename:
        srdf = join(model_path, cls.path, cls.srdf_subpath, cls.srdf_filename)
        reference = readParamsFromSrdf(model, srdf, False, cls.has_rotor_parameters, cls.ref_posture)
    else:
        reference = pin.neutral(model)
    if cls.free_flyer:  # the base class's addFreeFlyerJointLimits
        upper, lower = model.upperPositionLimit, model.lowerPositionLimit
        upper[:7], lower[:7] = 1, -1
        model.upperPositionLimit, model.lowerPositionLimit = upper, lower
    geometry = UrdfGeometry(path=urdf, package_dirs=(join(model_path, "../.."),), srdf=srdf)
    return ExampleParts(model, np.asarray(reference, dtype=float), geometry, urdf)


def _full(name: str) -> ExampleParts:
    """The package's own loader, meshes and all."""
    from example_robot_data.robots_loader import loader

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = loader(name)
    wrapper = found.robot
    reference = getattr(wrapper, "q0", None)
    reference = pin.neutral(wrapper.model) if reference is None else reference
    urdf = getattr(found, "df_path", None)
    geometry = BuiltGeometry(wrapper.visual_model, wrapper.collision_model)
    return ExampleParts(wrapper.model, np.asarray(reference, dtype=float), geometry, urdf)


def urdf_path(parts: ExampleParts) -> Path | None:
    """The robot's URDF file, if it has one (its mimic joints are read from it)."""
    return Path(parts.urdf) if parts.urdf and parts.urdf.endswith(".urdf") else None
