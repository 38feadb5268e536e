"""Robot specs: one line for a bad spec or URDF, mimic joints refused, plans portable across folders."""

from __future__ import annotations

import json

import pytest

import robots
from planner import InvalidInputError, RobotLoadError
from planner.cli import main
from tests.reliability.helpers import one_error_line

ALLOWED = (
    "a URDF file path, 'two-link', 'chain-N' (N unit links), or an example-robot-data name such as ur5, "
    "panda, kinova, z1, talos_arm"
)
LINK = (
    '<link name="{name}"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
    '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
)
JOINT = (
    '<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
    '<origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="10"/>'
    "{mimic}</joint>"
)


def arm_urdf(mimic: bool) -> str:
    """Three revolute joints in a row; with ``mimic`` the last follows the second (URDF <mimic>)."""
    links = "".join(LINK.format(name=n) for n in ("l1", "l2", "l3"))
    follow = '<mimic joint="leader" multiplier="2" offset="0"/>' if mimic else ""
    joints = JOINT.format(name="shoulder", parent="base", child="l1", mimic="")
    joints += JOINT.format(name="leader", parent="l1", child="l2", mimic="")
    joints += JOINT.format(name="follower", parent="l2", child="l3", mimic=follow)
    return f'<?xml version="1.0"?><robot name="arm"><link name="base"/>{links}{joints}</robot>'


@pytest.mark.parametrize("spec", [None, "", 3, ["two-link"]])
def test_a_spec_that_is_no_name_is_one_clear_error(spec):
    with pytest.raises(RobotLoadError) as info:
        robots.load(spec)
    assert str(info.value) == f"robot must be {ALLOWED}, got {spec!r}"


def test_joints_given_as_one_string_are_refused():
    with pytest.raises(RobotLoadError, match=r"^joints must be a list of joint names, got 'joint1'$"):
        robots.load("two-link", joints="joint1")
    with pytest.raises(RobotLoadError, match=r"^reference configuration must be 4 numbers, got 'x'$"):
        robots.load("two-link", reference="x")


@pytest.mark.parametrize(
    "text, reason",
    [
        ('<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
         '<child link="b"/></joint><link name="b"/></robot>',
         "Joint [j] is of type REVOLUTE but it does not specify limits"),
        ('<robot name="x"><link name="a">', "XML error XML_ERROR_MISMATCHED_ELEMENT at line 1 "
                                             "(XMLElement name=link)"),
        ("hello", "XML error XML_ERROR_PARSING_TEXT at line 1"),
    ],
)  # fmt: skip
def test_a_urdf_that_does_not_parse_is_one_line(text, reason, tmp_path, capfd):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    capfd.readouterr()
    code = main(["plan", str(path), "--q0", "0", "--qf", "1"])
    # capfd sees file descriptor 2 itself, where urdfdom prints: the whole of stderr is one line
    assert code == 2 and one_error_line(capfd.readouterr().err) == f"cannot read URDF '{path}': {reason}"


def test_a_urdf_path_that_is_a_directory(tmp_path):
    with pytest.raises(RobotLoadError, match=r"is a directory; give a URDF file path"):
        robots.load(tmp_path)


def test_planning_a_mimic_joint_is_refused(tmp_path, run):
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(mimic=True))
    follower = (
        "joint 'follower' of robot 'arm' mimics joint 'leader' (URDF <mimic>); mimic joints cannot be "
        "planned: choose joints without 'follower' and 'leader' (--joints)"
    )
    with pytest.raises(InvalidInputError) as info:
        robots.load(path)  # the default plans every joint
    assert str(info.value) == follower
    with pytest.raises(
        InvalidInputError, match=r"^joint 'leader' of robot 'arm' drives mimic joint 'follower'"
    ):
        robots.load(path, joints=["shoulder", "leader"])
    ran = run("plan", path, "--joints", "follower", "--q0", "0", "--qf", "1")
    assert ran.returncode == 2 and one_error_line(ran.stderr) == follower
    # the other joints plan, with leader and follower held together at the reference
    assert robots.load(path, joints=["shoulder"]).joints == ("shoulder",)
    plain = tmp_path / "plain.urdf"
    plain.write_text(arm_urdf(mimic=False))
    assert robots.load(plain).joints == ("shoulder", "leader", "follower")  # no <mimic>: all three


def test_a_plan_of_a_relative_urdf_replays_and_plots_from_another_folder(tmp_path, run, monkeypatch):
    made, elsewhere = tmp_path / "made", tmp_path / "elsewhere"
    made.mkdir()
    elsewhere.mkdir()
    (made / "arm.urdf").write_text(robots.two_link_urdf())
    monkeypatch.chdir(made)
    ran = run("plan", "arm.urdf", "--q0", "0", "0", "--qf", "1", "1", "--samples", "25", "--out", "plan.json")
    assert ran.returncode == 0, ran.stderr
    assert json.loads((made / "plan.json").read_text())["robot"] == str(made / "arm.urdf")
    monkeypatch.chdir(elsewhere)
    assert run("replay", "../made/plan.json", "--html", "plan.html").returncode == 0
    assert run("plot", "../made/plan.json", "--kind", "strobe", "--out", "plan.png").returncode == 0
    assert (elsewhere / "plan.html").stat().st_size > 0 and (elsewhere / "plan.png").stat().st_size > 0
