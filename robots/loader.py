"""``load(spec)``: a robot from a URDF path, the built-in two-link arm, or example-robot-data."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError, RobotLoadError
from robots.chain import CHAIN_PATTERN, chain_urdf
from robots.model import Robot, reduce
from robots.two_link import TWO_LINK_NAME, two_link_urdf
from robots.urdf import mimic_joints, quietly


def example_robot_names() -> list[str]:
    """Names example-robot-data can load (ur5, panda, kinova, z1, talos_arm, ...)."""
    import example_robot_data

    return sorted(example_robot_data.robots_loader.ROBOTS)


def has_floating_base(name: str) -> bool:
    """True for an example-robot-data robot whose loader adds a free-flyer root (legged, humanoid, ...)."""
    import example_robot_data

    loader = example_robot_data.robots_loader.ROBOTS.get(name)
    return bool(getattr(loader, "free_flyer", False))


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
            except gripper and finger joints. The others are locked.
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
        visual = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.VISUAL)
        collision = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
        ref = pin.neutral(model) if reference is None else reference
        return reduce(text, model, visual, collision, joints, _checked(model, ref), text)
    path = Path(text)
    if path.suffix.lower() == ".urdf" or os.sep in text or path.exists():
        return _load_urdf(path, joints, package_dirs, reference)
    if text in example_robot_names():
        return _load_example(text, joints, reference)
    raise RobotLoadError(f"unknown robot '{text}': give {_describe_allowed()}")


def _load_example(name: str, joints: list[str] | None, reference: np.ndarray | None) -> Robot:
    """An example-robot-data robot; its loader's or Pinocchio's own errors become one RobotLoadError.

    Some entries do not load with the installed example-robot-data and Pinocchio (so100's
    model has two frames named "gripper", which Pinocchio's model reduction refuses; cassie
    needs an SDF reader this Pinocchio lacks): the
    message names the robot and the library's reason instead of a traceback.
    """
    from example_robot_data.robots_loader import loader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = loader(name)
        wrapper = found.robot
        ref = getattr(wrapper, "q0", None)
        ref = pin.neutral(wrapper.model) if ref is None else ref
        ref = ref if reference is None else reference
        return reduce(
            name,
            wrapper.model,
            wrapper.visual_model,
            wrapper.collision_model,
            joints,
            _checked(wrapper.model, ref),
            name,
            mimic_joints(Path(found.df_path)) if getattr(found, "df_path", None) else {},
        )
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
    geoms = []
    for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
        try:
            geoms.append(
                quietly(path, lambda k=kind: pin.buildGeomFromUrdf(model, str(path), k, package_dirs=dirs))
            )
        except RobotLoadError as exc:  # meshes that cannot be found: plan without that geometry
            reason = str(exc).partition(": ")[2]
            warnings.warn(f"{path.name}: no {kind.name.lower()} geometry ({reason})", stacklevel=3)
            geoms.append(None)
    ref = pin.neutral(model) if reference is None else reference
    # the absolute path: a plan made here can be replayed and plotted from any folder
    source = str(path.resolve())
    return reduce(
        path.stem, model, geoms[0], geoms[1], joints, _checked(model, ref), source, mimic_joints(path)
    )
