"""``fourier-plan plan`` options for limits, obstacles, goals and via points, and their errors."""

import json

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.cli import main
from tests.constraint_cases import OBSTACLE_SPHERE, UR5_PAN_QF, UR5_Q0

UR5 = ["plan", "ur5", "--q0", *map(str, UR5_Q0), "--samples", "31", "--accel-weight", "1e-3"]


def run(argv, capsys):
    """main(argv) in this process: (exit code, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_obstacle_option_plans_around_a_sphere_and_saves_it(capsys, tmp_path):
    c, r = OBSTACLE_SPHERE["center"], OBSTACLE_SPHERE["radius"]
    out = tmp_path / "plan.json"
    code, stdout, err = run(
        [*UR5, "--qf", *map(str, UR5_PAN_QF), "--tf", "1.5", "--obstacle", f"sphere:{c[0]},{c[1]},{c[2]},{r}",
         "--json", "--out", str(out)],
        capsys,
    )  # fmt: skip
    assert code == 0, err
    summary = json.loads(stdout)
    assert summary["status"] == "success"
    assert summary["margins"]["obstacles"] >= -1e-6
    doc = json.loads(out.read_text())
    assert doc["extra"]["obstacles"] == [{"type": "sphere", "center": c, "radius": r}]


def test_obstacles_file_is_read(capsys, tmp_path):
    path = tmp_path / "obstacles.json"
    path.write_text(
        json.dumps({"obstacles": [{"type": "box", "center": [2, 2, 2], "size": [0.1, 0.1, 0.1]}]})
    )
    argv = [*UR5, "--qf", *map(str, UR5_PAN_QF), "--tf", "1.5", "--obstacles", str(path), "--json"]
    code, stdout, err = run(argv, capsys)
    assert code == 0, err
    assert "obstacles" in json.loads(stdout)["margins"]


def test_goal_pose_option_reaches_the_frame_target(capsys, tmp_path):
    robot = robots.load("ur5")
    data = robot.model.createData()
    out = tmp_path / "goal.json"
    position, rpy_deg = [0.35, 0.25, 0.45], [180.0, 0.0, 90.0]
    code, _, err = run(
        [*UR5, "--tf", "1.5", "--frame", "tool0", "--goal-position", *map(str, position), "--goal-rpy",
         *map(str, rpy_deg), "--degrees", "--out", str(out)],
        capsys,
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["extra"]["frame"] == "tool0"
    qf = np.array(doc["parameters"]["qf"])
    pin.framesForwardKinematics(robot.model, data, qf)
    final = data.oMf[robot.model.getFrameId("tool0")]
    assert np.linalg.norm(final.translation - position) < 1e-6
    target = pin.rpy.rpyToMatrix(*np.deg2rad(rpy_deg))
    assert np.linalg.norm(pin.log3(target.T @ final.rotation)) < 1e-6


def test_limit_options_reach_the_problem(capsys):
    code, stdout, err = run([*UR5, "--qf", *map(str, UR5_PAN_QF), "--tf", "1.5", "--no-velocity-limits",
                             "--torque-limit", "100", "--accel-limit", "50", "--json"], capsys)  # fmt: skip
    assert code == 0, err
    margins = json.loads(stdout)["margins"]
    assert "velocity_limits" not in margins
    assert {"torque_limits", "acceleration_limits"} <= set(margins)


def test_infeasible_torque_limit_exits_1_naming_it(capsys):
    argv = ["plan", "ur5", "--joints", "shoulder_pan_joint", "--q0", "0", "--qf", "1", "--tf", "0.5",
            "--samples", "31", "--torque-limit", "20", "--no-velocity-limits"]  # fmt: skip
    code, _, err = run(argv, capsys)
    assert code == 1
    assert err.startswith("fourier-plan: plan infeasible: torque_limits: |tau| exceeds the limit by up to")
    assert "shoulder_pan_joint" in err


QF = ["--qf", *map(str, UR5_PAN_QF)]


@pytest.mark.parametrize(
    "extra, message",
    [
        ([*QF, "--obstacle", "cube:1,2,3,4"], "obstacle 'cube:1,2,3,4' is not one of sphere"),
        ([*QF, "--obstacle", "sphere:1,2,3"], "has 3 values; sphere takes 4"),
        (["--goal-position", "0.3", "0.3", "0.4"], "--goal-position and --via-position need --frame"),
        ([*QF, "--goal-rpy", "0", "0", "0"], "--goal-rpy needs --goal-position"),
        ([], "give --qf (final joint positions) or --frame with --goal-position"),
        (["--frame", "hand", "--goal-position", "0.3", "0.3", "0.4"], "robot 'ur5' has no frame 'hand'"),
        ([*QF, "--self-collision", "wrist_3_link"], "must be two link names: LINK_A,LINK_B"),
        ([*QF, "--via", "0.5"], "--via '0.5' needs a time and values"),
        ([*QF, "--via", "later:1,2,3,4,5,6"], "must look like T:v1,v2,... with T a time"),
        ([*QF, "--frame", "tool0", "--via-position", "0.5:1,2"], "needs a time and 3 values"),
        ([*QF, "--torque-limit", "10", "--no-torque-limits"], "give --torque-limit or --no-torque-limits"),
        ([*QF, "--velocity-limit", "0"], "velocity_limits must be > 0"),
        (
            [*QF, "--obstacles", "/nonexistent/obstacles.json"],
            "obstacle file '/nonexistent/obstacles.json' does not",
        ),
        ([*QF, "--clearance", "-1"], "clearance must be a finite distance >= 0"),
    ],
)
def test_bad_constraint_options_are_one_line_and_exit_2(capsys, extra, message):
    code, _, err = run([*UR5, *extra], capsys)
    assert code == 2
    assert err.startswith("fourier-plan: error: ")
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_a_move_no_trajectory_can_make_exits_non_zero_at_once_and_check_warns(capsys, tmp_path):
    """ur5's base joint 1.5 rad in 0.4 s (3.75 rad/s on average, URDF 3.15 rad/s): plan says why
    on stderr and writes no file; check accepts the file (valid) and warns on stderr."""
    qf = list(UR5_Q0)
    qf[0] += 1.5
    out = tmp_path / "plan.json"
    code, _, err = run([*UR5, "--qf", *map(str, qf), "--tf", "0.4", "--out", str(out)], capsys)
    assert code != 0 and not out.exists()
    assert "must move 1.5 rad from the start to the end in 0.4 s (3.75 rad/s on average)" in err
    assert "a final time of at least 0.476 s could" in err
    problem = tmp_path / "fast.toml"
    problem.write_text(f'robot = "ur5"\nq0 = {list(UR5_Q0)}\nqf = {qf}\ntf = 0.4\n')
    code, stdout, err = run(["check", str(problem)], capsys)
    assert code == 0 and stdout.startswith("ok: ur5")
    assert err.startswith("fourier-plan: check: warning: velocity_limits: joint shoulder_pan_joint must move")
