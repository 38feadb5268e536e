"""robots.load: URDF files, example-robot-data names, the generated two-link arm, joint selection."""

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.exceptions import InvalidInputError, RobotLoadError


def test_two_link_matches_figure_1():
    r = robots.load("two-link")
    assert r.joints == ("joint1", "joint2")
    inertias = r.model.inertias
    for i in (1, 2):
        assert inertias[i].mass == pytest.approx(1.0)
        np.testing.assert_allclose(inertias[i].lever, [0.5, 0, 0])
        assert inertias[i].inertia[2, 2] == pytest.approx(0.1)  # about the centre of mass
    assert r.model.jointPlacements[2].translation[0] == pytest.approx(1.0)
    # Continuous joints: no position limit; URDF effort/velocity 0 means no limit.
    assert (
        np.all(np.isinf(r.lower)) and np.all(np.isinf(r.effort_limit)) and np.all(np.isinf(r.velocity_limit))
    )
    assert r.visual_model.ngeoms >= 2 and r.collision_model.ngeoms == 2


def test_panda_fingers_are_locked_by_default():
    r = robots.load("panda")
    assert r.n == 7 and not any("finger" in j for j in r.joints)
    assert r.full_model.nq == 9


def test_explicit_joint_subset_locks_the_rest():
    r = robots.load("ur5", joints=["shoulder_lift_joint", "elbow_joint"])
    assert r.n == 2 and r.joints == ("shoulder_lift_joint", "elbow_joint")
    full = r.full_configuration(np.array([[0.3, -0.4]]))[0]
    assert full[1] == pytest.approx(0.3) and full[2] == pytest.approx(-0.4)


def test_continuous_joints_map_angles_to_configurations():
    r = robots.load("kinova")
    assert r.model.nq == 9 and r.n == 6
    q = np.random.default_rng(0).uniform(-3, 3, size=(5, 6))
    np.testing.assert_allclose(r.angles(r.configuration(q)), q, atol=1e-12)
    assert np.isinf(r.lower[0]) and np.isfinite(r.lower[1])


def test_load_from_urdf_path(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(robots.two_link_urdf())
    r = robots.load(path)
    assert r.joints == ("joint1", "joint2") and r.source == str(path)
    ref = robots.load("two-link")
    q = np.array([0.3, -0.2])
    data, ref_data = r.model.createData(), ref.model.createData()
    c = r.configuration(q[None])[0]
    np.testing.assert_allclose(pin.rnea(r.model, data, c, q, q), pin.rnea(ref.model, ref_data, c, q, q))


def test_example_robot_data_urdf_path_loads_with_meshes():
    import example_robot_data

    loader = example_robot_data.robots_loader.ROBOTS["ur5"]()
    r = robots.load(loader.df_path)
    assert r.n == 6 and r.visual_model is not None and r.visual_model.ngeoms > 0


@pytest.mark.parametrize(
    "spec, pattern",
    [("no-such-robot", "unknown robot 'no-such-robot'"), ("/tmp/missing/arm.urdf", "does not exist")],
)
def test_unknown_robot_or_missing_file(spec, pattern):
    with pytest.raises(RobotLoadError, match=pattern):
        robots.load(spec)


def test_bad_joint_selection():
    with pytest.raises(InvalidInputError, match="unknown joint 'nope'"):
        robots.load("ur5", joints=["nope"])
    with pytest.raises(InvalidInputError, match="model's order"):
        robots.load("ur5", joints=["elbow_joint", "shoulder_lift_joint"])


def test_broken_urdf_is_a_clear_error(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'/><joint")
    with pytest.raises(RobotLoadError, match="cannot read URDF"):
        robots.load(path)


def test_an_example_robot_that_does_not_load_is_one_robot_error():
    """so100's model has two frames named "gripper": Pinocchio's reduction refuses it (a ValueError)."""
    if "so100" not in robots.example_robot_names():
        pytest.skip("this example-robot-data has no so100")
    with pytest.raises(RobotLoadError) as info:
        robots.load("so100")
    text = str(info.value)
    assert text.startswith("example-robot-data robot 'so100' cannot be loaded here (")
    assert "Several frames match the filter" in text and "\n" not in text
    assert text.endswith("give another robot or its URDF file")


def test_the_cli_reports_it_in_one_line(capsys):
    from planner.cli import main

    if "so100" not in robots.example_robot_names():
        pytest.skip("this example-robot-data has no so100")
    assert main(["plan", "so100", "--q0", "0", "--qf", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fourier-plan: error: example-robot-data robot 'so100' cannot be loaded")
    assert len(err.strip().splitlines()) == 1


def test_a_robot_of_finger_joints_only_lists_the_joints_to_name(tmp_path):
    path = tmp_path / "finger.urdf"
    path.write_text(robots.chain_urdf(2).replace('"joint1"', '"finger_a"').replace('"joint2"', '"finger_b"'))
    with pytest.raises(InvalidInputError, match=r"no joint to plan by default .* from: finger_a, finger_b$"):
        robots.load(str(path))
    assert robots.load(str(path), joints=["finger_a", "finger_b"]).n == 2


def test_hands_wheels_and_casters_are_locked_by_default(tmp_path):
    names = ["arm_1_joint", "hand_index_joint", "wheel_left_joint", "caster_back_1_joint"]
    text = robots.chain_urdf(4)
    for i, name in enumerate(names, start=1):
        text = text.replace(f'"joint{i}"', f'"{name}"')
    path = tmp_path / "mobile.urdf"
    path.write_text(text)
    assert robots.load(str(path)).joints == ("arm_1_joint",)
    assert robots.load(str(path), joints=names[:2]).n == 2  # still plannable when named
