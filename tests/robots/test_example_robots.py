"""example-robot-data robots load as the package's own loader builds them, their meshes on first use."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots.example_robots import _data_only, load_parts
from robots.geometry import UrdfGeometry

# Arms of the reliability sweep (talos_arm with rotor parameters in its SRDF) and a free-flyer.
NAMES = ["ur5", "panda", "kinova", "z1", "talos_arm", "bravo7_no_ee", "solo12"]


def package_loader(name: str):
    from example_robot_data.robots_loader import loader

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return loader(name)


def same_geometry(a: pin.GeometryModel, b: pin.GeometryModel) -> None:
    assert a.ngeoms == b.ngeoms
    for x, y in zip(a.geometryObjects, b.geometryObjects, strict=True):
        assert (x.name, x.parentJoint, x.parentFrame, x.meshPath) == (
            y.name,
            y.parentJoint,
            y.parentFrame,
            y.meshPath,
        )
        np.testing.assert_array_equal(x.placement.homogeneous, y.placement.homogeneous)
        np.testing.assert_array_equal(x.meshScale, y.meshScale)
    pairs = {(p.first, p.second) for p in a.collisionPairs}
    assert pairs == {(p.first, p.second) for p in b.collisionPairs}


@pytest.mark.parametrize("name", NAMES)
def test_the_model_reference_and_meshes_are_the_package_loaders(name):
    if name not in robots.example_robot_names():
        pytest.skip(f"{name} is not in this example-robot-data")
    parts = load_parts(name)
    assert isinstance(parts.geometry, UrdfGeometry)  # the light way: meshes left for later
    theirs = package_loader(name).robot
    assert parts.model == theirs.model  # joints, inertias, limits, armature (rotor parameters)
    np.testing.assert_array_equal(parts.reference, theirs.q0)
    same_geometry(parts.geometry.build(parts.model, "visual"), theirs.visual_model)
    same_geometry(parts.geometry.build(parts.model, "collision"), theirs.collision_model)


def test_the_reduced_robot_reads_its_meshes_once_on_first_use():
    ur5 = robots.load("ur5")
    assert ur5._geometries == {}  # nothing read by load()
    visual = ur5.visual_model
    assert visual is ur5.visual_model and visual.ngeoms == 7
    assert set(ur5._geometries) == {"visual"}
    collision = ur5.collision_model
    assert collision.ngeoms == 8 and len(collision.collisionPairs) > 0  # the SRDF's pairs are kept


def test_locked_joints_carry_their_meshes_to_the_reduced_model():
    full = robots.load("ur5")
    three = robots.load("ur5", joints=list(full.joints[:3]))
    assert three.model.njoints == 4
    assert three.visual_model.ngeoms == full.visual_model.ngeoms  # the wrist's meshes ride on joint 3
    assert max(g.parentJoint for g in three.visual_model.geometryObjects) == 3


def test_loaders_with_code_of_their_own_use_the_package():
    from example_robot_data.robots_loader import ROBOTS

    assert _data_only(ROBOTS["ur5"])
    custom = [name for name in ("panda_collision", "talos_legs", "human") if name in ROBOTS]
    assert custom and not any(_data_only(ROBOTS[name]) for name in custom)
