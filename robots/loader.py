"""``load(spec)``: a robot from a URDF path, the built-in two-link arm, or example-robot-data."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError, RobotLoadError
from robots.chain import CHAIN_PATTERN, chain_urdf
from robots.example_robots import example_robot_names, load_parts, urdf_path
from robots.geometry import UrdfGeometry
from robots.model import Robot, reduce
from robots.two_link import TWO_LINK_NAME, two_link_urdf
from robots.urdf import mimic_joints, quietly


def _describe_allowed() -> str:
    return (
        f"a URDF file path, '{TWO_LINK_NAME}', 'chain-N' (N unit links), "
        "or an example-robot-data name such as ur5, panda, kinova, z1, talos_arm"
    )


def load(
    spec: str | os.PathLike,
    joints: list[str] | None = None,
    package_dirs: list[str] | None = None,
    reference: np.ndarray | None = None,
) -> Robot:
    """Load a robot and keep only the planned joints free.

    Args:
        spec: a URDF file path, ``"two-link"`` (the paper's Figure 1 arm), ``"chain-N"``
            (a planar chain of N unit links, :mod:`robots.chain`), or an
            example-robot-data name (``"ur5"``, ``"panda"``, ``"kinova"``, ...).
        joints: joint names to plan, in model order; default: every 1-dof joint
            except those whose names hold one of ``robots.model.EXCLUDED_WORDS`` (gripper,
            finger, thumb, hand, wheel, caster, suspension). The others are locked.
        package_dirs: where ``package://`` mesh URIs of a URDF file are resolved.
        reference: full-model configuration at which locked joints are held;
            default: the robot's reference posture (example-robot-data) or neutral.
    """
    if not isinstance(spec, (str, os.PathLike)) or not os.fspath(spec):
        raise RobotLoadError(f"robot must be {_describe_allowed()}, got {spec!r}")
    text = os.fspath(spec)
    if joints is not None and (
        isinstance(joints, str) or not all(isinstance(j, str) for j in joints)  # type: ignore[union-attr]
    ):
        raise RobotLoadError(f"joints must be a list of joint names, got {joints!r}")
    chain = CHAIN_PATTERN.fullmatch(text)
    if text == TWO_LINK_NAME or chain:
        xml = two_link_urdf() if chain is None else chain_urdf(int(chain.group(1)))
        model = pin.buildModelFromXML(xml)
        ref = pin.neutral(model) if reference is None else reference
        return reduce(text, model, UrdfGeometry(xml=xml), joints, _checked(model, ref), text)
    path = Path(text)
    if path.suffix.lower() == ".urdf" or os.sep in text or path.exists():
        return _load_urdf(path, joints, package_dirs, reference)
    if text in example_robot_names():
        return _load_example(text, joints, reference)
    raise RobotLoadError(f"unknown robot '{text}': give {_describe_allowed()}")


def _load_example(name: str, joints: list[str] | None, reference: np.ndarray | None) -> Robot:
    """An example-robot-data robot (:mod:`robots.example_robots`: its meshes read on first use);
    its loader's or Pinocchio's own errors become one RobotLoadError.

    Some entries do not load with the installed example-robot-data and Pinocchio (so100's
    model has two frames named "gripper", which Pinocchio's model reduction refuses; cassie
    needs an SDF reader this Pinocchio lacks): the
    message names the robot and the library's reason instead of a traceback.
    """
    try:
        parts = load_parts(name)
        ref = parts.reference if reference is None else reference
        urdf = urdf_path(parts)
        mimic = mimic_joints(urdf) if urdf is not None else {}
        return reduce(name, parts.model, parts.geometry, joints, _checked(parts.model, ref), name, mimic)
    except InvalidInputError:  # ours already (mimic joints, a bad joint list): as it is
        raise
    except (ValueError, RuntimeError, OSError, ImportError, IndexError, KeyError, AttributeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise RobotLoadError(
            f"example-robot-data robot '{name}' cannot be loaded here ({reason}); "
            "give another robot or its URDF file"
        ) from None


def _checked(model: pin.Model, reference: object) -> np.ndarray:
    """The reference configuration as nq finite numbers, else RobotLoadError."""
    try:
        values = np.asarray(reference, dtype=float)
    except (TypeError, ValueError):
        raise RobotLoadError(
            f"reference configuration must be {model.nq} numbers, got {reference!r}"
        ) from None
    if values.shape != (model.nq,):
        raise RobotLoadError(
            f"reference configuration has {values.size} values; the model needs nq = {model.nq}"
        )
    if not np.all(np.isfinite(values)):
        raise RobotLoadError(f"reference configuration must be finite numbers, got {values.tolist()}")
    return values


def _load_urdf(
    path: Path,
    joints: list[str] | None,
    package_dirs: list[str] | None,
    reference: np.ndarray | None,
) -> Robot:
    if path.is_dir():
        raise RobotLoadError(f"URDF file '{path}' is a directory; give {_describe_allowed()}")
    if not path.is_file():
        raise RobotLoadError(f"URDF file '{path}' does not exist; give {_describe_allowed()}")
    model = quietly(path, lambda: pin.buildModelFromUrdf(str(path)))
    # package://NAME/... resolves against any folder holding NAME: try every ancestor.
    dirs = [str(p) for p in (package_dirs or [])] + [str(p) for p in path.resolve().parents]
    geometry = UrdfGeometry(path=str(path), package_dirs=tuple(dirs))  # meshes read on first use
    ref = pin.neutral(model) if reference is None else reference
    # the absolute path: a plan made here can be replayed and plotted from any folder
    source = str(path.resolve())
    return reduce(path.stem, model, geometry, joints, _checked(model, ref), source, mimic_joints(path))
