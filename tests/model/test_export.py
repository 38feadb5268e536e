"""Exports a controller can consume: exact closed-form samples at a fixed rate, as CSV, NPZ, ROS YAML."""

import math

import numpy as np
import pytest
import yaml

import robots
from planner import Problem, solve
from planner.cli import main
from planner.model.export import sample_times
from planner.model.result import Result

EXAMPLE1 = ["two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees"]


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    robot = robots.load("ur5")
    problem = Problem(robot, [0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3],
                      tf=2.0, samples=41, accel_weight=1e-3)  # fmt: skip
    result = solve(problem)
    assert result.success, result.message
    path = tmp_path_factory.mktemp("export") / "plan.json"
    result.save(path)
    return result, path


@pytest.mark.parametrize(
    "t0, tf, rate", [(0.0, 2.0, 100.0), (0.0, 1.234, 100.0), (0.5, 2.0, 7.3), (0.0, 1.0, 3.0)]
)
def test_row_count_and_times(t0, tf, rate):
    t = sample_times(t0, tf, rate)
    on_grid = abs((tf - t0) * rate - round((tf - t0) * rate)) < 1e-9
    assert t.size == math.floor((tf - t0) * rate + 1e-9) + 1 + (0 if on_grid else 1)
    assert t[0] == t0 and t[-1] == tf
    np.testing.assert_array_equal(t[:-1], t0 + np.arange(t.size - 1) / rate)


def test_sample_values_equal_the_closed_form_at_the_export_times(plan):
    result, _ = plan
    # 20 Hz over 2 s hits the 41 solver samples: the NLP's basis matrices and RNEA derivatives
    # (another code path; its times t0 + T s differ from t0 + k/rate in the last bit, hence 1e-9)
    s = result.sample(rate=20.0)
    assert len(s) == 41 and s.joint_names == result.joints
    for name in ("q", "qd", "qdd", "tau"):
        scale = max(1.0, np.abs(getattr(result, name)).max())
        np.testing.assert_allclose(getattr(s, name), getattr(result, name), rtol=0, atol=1e-9 * scale)
    for order, name in enumerate(("q", "qd", "qdd")):  # the closed form at the export times
        np.testing.assert_allclose(getattr(s, name), result.trajectory(s.t, order), rtol=0, atol=1e-12)
    odd = result.sample(rate=7.3)
    for order, name in enumerate(("q", "qd", "qdd")):
        np.testing.assert_allclose(getattr(odd, name), result.trajectory(odd.t, order), rtol=0, atol=1e-12)


def test_csv_export(plan, tmp_path):
    result, path = plan
    out = tmp_path / "traj.csv"
    assert main(["export", str(path), "--rate", "50", "--format", "csv", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# units: t [s], q [rad], qd [rad/s], qdd [rad/s^2], tau [N m]")
    joints = result.joints
    assert lines[1].split(",") == ["t"] + [f"{k}_{j}" for k in ("q", "qd", "qdd", "tau") for j in joints]
    table = np.loadtxt(out, delimiter=",", skiprows=2)
    assert table.shape == (101, 1 + 4 * len(joints))
    np.testing.assert_allclose(table[:, 1:7], result.trajectory(table[:, 0]), rtol=0, atol=1e-12)


def test_npz_export(plan, tmp_path):
    result, path = plan
    out = tmp_path / "traj.npz"
    assert main(["export", str(path), "--rate", "30", "--out", str(out)]) == 0
    data = np.load(out)
    assert sorted(data.files) == ["joint_names", "q", "qd", "qdd", "t", "tau"]
    assert tuple(data["joint_names"]) == result.joints and data["t"].size == 61
    np.testing.assert_allclose(data["qd"], result.trajectory(data["t"], 1), rtol=0, atol=1e-12)


def test_ros_yaml_loads_back(plan, tmp_path):
    result, path = plan
    out = tmp_path / "traj.yaml"
    assert main(["export", str(path), "--rate", "7.3", "--format", "ros", "--out", str(out)]) == 0
    doc = yaml.safe_load(out.read_text())
    assert doc["joint_names"] == list(result.joints)
    assert len(doc["points"]) == math.floor(2.0 * 7.3) + 2
    last = doc["points"][-1]
    assert last["time_from_start"] == {"sec": 2, "nanosec": 0}
    assert set(last) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    second = doc["points"][1]["time_from_start"]
    assert second["sec"] == 0 and second["nanosec"] == round(1e9 / 7.3)
    np.testing.assert_allclose(last["positions"], result.trajectory.qf, atol=1e-12)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--rate", "0"], "rate must be a finite number of samples per second > 0"),
        (["--rate", "100", "--out", "/no/such/dir/x.csv"], "directory '/no/such/dir' does not exist"),
        (["--rate", "100", "--out", "x.txt"], "cannot tell the export format"),
        (["--rate", "100", "--format", "csv", "--out", ""], "--out file name is empty"),
    ],
)
def test_export_errors_are_one_line(plan, tmp_path, capsys, extra, message):
    _, path = plan
    args = ["export", str(path), *extra]
    if "--out" not in extra:
        args += ["--out", str(tmp_path / "x.csv")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_initial_guess_only_writes_the_cubic(tmp_path, capsys):
    cubic = tmp_path / "cubic.json"
    assert main(["plan", *EXAMPLE1, "--tf", "1", "--initial-guess-only", "--out", str(cubic)]) == 0
    guess = Result.load(cubic)
    assert guess.cost == pytest.approx(387.49, abs=0.01) and guess.nit == 0
    assert np.allclose(guess.trajectory.a, 0) and np.allclose(guess.trajectory.b, 0)
    optimal = tmp_path / "optimal.json"
    assert main(["plan", *EXAMPLE1, "--tf", "1", "--out", str(optimal)]) == 0
    figure = tmp_path / "history.png"
    assert main(["plot", str(cubic), str(optimal), "--out", str(figure), "--labels", "cubic", "optimal"]) == 0
    assert figure.stat().st_size > 0
