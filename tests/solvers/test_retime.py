"""Retiming: the same path at another duration (exact time scaling), or the shortest the limits allow."""

import json
from dataclasses import replace

import numpy as np
import pytest

import robots
from planner import Problem, solve
from planner.cli import main
from planner.model.result import Result
from planner.solvers.retime import retime

UR5_Q0 = [0.0, -1.2, 1.0, -1.4, -1.5, 0.0]
UR5_QF = [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    problem = Problem(robots.load("ur5"), UR5_Q0, UR5_QF, tf=2.0, samples=25, accel_weight=1e-3)
    result = solve(problem)
    assert result.success, result.message
    path = tmp_path_factory.mktemp("retime") / "plan.json"
    result.save(path)
    return result, path


def _peak_velocity(result: Result) -> float:
    t = np.linspace(result.trajectory.t0, result.tf, 2001)
    return float(np.abs(result.trajectory(t, 1)).max())


def test_tf_doubles_the_duration_and_halves_the_peak_velocity(plan, tmp_path):
    result, path = plan
    out = tmp_path / "slow.json"
    assert main(["retime", str(path), "--tf", "4", "--out", str(out)]) == 0
    slow = Result.load(out)
    assert slow.tf == pytest.approx(4.0, rel=1e-15)
    assert _peak_velocity(slow) == pytest.approx(_peak_velocity(result) / 2, rel=1e-12)
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(slow.trajectory(4.0 * s), result.trajectory(2.0 * s), atol=1e-12)  # same path
    record = slow.extra["retimed"]
    assert record["from_tf"] == 2.0 and record["mode"] == "tf" and record["from_file"] == str(path)
    assert record["speed_factor"] == pytest.approx(0.5)


def test_torques_are_recomputed_with_gravity(plan):
    result, _ = plan
    slow = retime(result, tf=4.0)
    robot = robots.load("ur5")
    np.testing.assert_allclose(slow.tau, robot.inverse_dynamics(slow.q, slow.qd, slow.qdd), atol=1e-9)
    # gravity does not scale: the slow torques are not the fast ones divided by 4
    assert np.abs(slow.tau - result.tau / 4).max() > 1.0


@pytest.mark.parametrize(
    "limits, active",
    [
        ({"velocity_limits": 0.5}, "velocity_limits"),
        ({"accel_limits": 2.0}, "acceleration_limits"),
        ({"jerk_limits": 5.0}, "jerk_limits"),
        ({"torque_limits": [60, 60, 40, 10, 10, 10], "velocity_limits": False}, "torque_limits"),
    ],
)
def test_to_limits_ends_with_one_limit_active(plan, limits, active):
    result, _ = plan
    fast = retime(result, to_limits=True, limits=limits)
    assert fast.success, fast.message
    assert fast.extra["retimed"]["active_limit"] == active
    bound = np.atleast_1d(np.asarray(next(iter(limits.values())), dtype=float)).max()
    assert abs(fast.margins[active]) <= 1e-6 * bound
    for name, margin in fast.margins.items():
        assert margin >= -1e-9, name


def test_to_limits_from_the_command_line(plan, tmp_path, capsys):
    _, path = plan
    out = tmp_path / "fast.json"
    code = main(["retime", str(path), "--to-limits", "--velocity-limit", "1.0", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "success"
    record = Result.load(out).extra["retimed"]
    assert record["mode"] == "to_limits" and record["active_limit"] == "velocity_limits"


def test_retime_errors(plan, tmp_path, capsys):
    _, path = plan
    assert main(["retime", str(path), "--tf", "-1", "--out", str(tmp_path / "x.json")]) == 2
    assert "tf must be later than t0 = 0 s" in capsys.readouterr().err
    assert (
        main(["retime", str(path), "--to-limits", "--torque-limit", "1", "--out", str(tmp_path / "x.json")])
        == 2
    )
    assert "gravity alone needs" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_a_file_with_fewer_samples_than_the_k_rule_still_retimes():
    """A trajectory file written before the K rule (K = 4 on 21 samples) is checked on 41."""
    robot = robots.load("two-link")
    result = solve(Problem(robot, [0.0, 0.5], [2.0, 1.0], tf=1.0, terms=4, samples=41))
    assert result.success, result.message
    rows = {k: getattr(result, k)[::2] for k in ("t", "q", "qd", "qdd", "tau")}  # 21 of the 41
    old = replace(result, extra={}, **rows)
    slow = retime(old, tf=2.0)
    assert slow.success, slow.message
    assert len(slow.t) == 41 and slow.tf == pytest.approx(2.0)
