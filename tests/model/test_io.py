"""JSON trajectory files: documented keys, exact round trip, atomic writes, clear errors."""

import json

import numpy as np
import pytest

from planner import InvalidInputError, solve
from planner.io import load_result, save_result
from planner.model.paper import example1


@pytest.fixture(scope="module")
def result():
    return solve(example1("free_time", samples=51))


def test_schema_keys_and_units(result, tmp_path):
    path = tmp_path / "plan.json"
    result.save(path)
    doc = json.loads(path.read_text())
    for key in ("robot", "joints", "tf", "cost", "t", "q", "qd", "qdd", "tau", "parameters"):
        assert key in doc
    assert doc["robot"] == "two-link" and doc["joints"] == ["joint1", "joint2"]
    assert len(doc["t"]) == 51 and np.shape(doc["q"]) == (51, 2) and np.shape(doc["tau"]) == (51, 2)
    assert doc["parameters"]["terms"] == 2 and np.shape(doc["parameters"]["a"]) == (2, 2)
    assert doc["tf"] == pytest.approx(2.0)


def test_round_trip_reproduces_the_trajectory_exactly(result, tmp_path):
    path = tmp_path / "plan.json"
    save_result(result, path)
    loaded = load_result(path)
    t = np.random.default_rng(0).uniform(0, result.tf, 37)
    for order in range(4):
        # JSON floats are written with repr: the round trip is bit-exact.
        np.testing.assert_array_equal(loaded.trajectory(t, order), result.trajectory(t, order))
    np.testing.assert_array_equal(loaded.tau, result.tau)
    assert loaded.cost == result.cost and loaded.status == result.status and loaded.joints == result.joints


def test_write_is_atomic(result, tmp_path):
    path = tmp_path / "plan.json"
    path.write_text("previous content")
    bad = result.__class__(**{**result.__dict__, "extra": {"not json": object()}})
    with pytest.raises(TypeError):
        save_result(bad, path)
    assert path.read_text() == "previous content"  # the old file is intact
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]  # no temp file left behind


def test_missing_directory_is_a_clear_error(result, tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist"):
        save_result(result, tmp_path / "no" / "plan.json")


@pytest.mark.parametrize(
    "content, pattern",
    [("{not json", "not valid JSON"), ('{"format": "other"}', "not a fourier-planner trajectory file")],
)
def test_bad_files(tmp_path, content, pattern):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(InvalidInputError, match=pattern):
        load_result(path)
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_result(tmp_path / "missing.json")


def test_problem_round_trip_replays_the_same_plan(tmp_path):
    from planner.io import load_problem

    problem = example1("state_constrained", samples=51)
    problem.save(tmp_path / "problem.json")
    loaded = load_problem(tmp_path / "problem.json")
    a, b = solve(problem), solve(loaded)
    assert a.cost == b.cost and np.array_equal(a.x, b.x)  # same input, same output, bit for bit


def test_problem_round_trip_keeps_every_field(tmp_path):
    import robots
    from planner import Problem
    from planner.io import load_problem, problem_to_dict
    from planner.model.obstacles import Box, Sphere
    from planner.model.targets import FrameTarget, ViaPoint

    problem = Problem(
        robots.load("ur5"), q0=[-0.6, -1.2, 1.4, -1.8, -1.57, 0.0],
        goal=FrameTarget("tool0", [0.5, 0.49, 0.27], np.eye(3)),
        obstacles=[Sphere([0.011, 0.012, 0.514], 0.06), Box([1, 1, 1], [0.1, 0.2, 0.3])],
        torque_limits=[100, np.inf, 100, 20, 20, 20], accel_limits=20.0, tf=1.5, samples=31,
        accel_weight=1e-3, via_points=[ViaPoint(0.7, q=[0, -1.2, 1.4, -1.8, -1.57, 0.0])],
        self_collision=[("wrist_2_link", "shoulder_link")],
    )  # fmt: skip
    problem.save(tmp_path / "problem.json")
    loaded = load_problem(tmp_path / "problem.json")
    assert problem_to_dict(loaded) == problem_to_dict(problem)
    assert np.isinf(loaded.torque_limits[1])  # an unlimited joint stays unlimited


def test_bad_problem_file(tmp_path):
    from planner.io import load_problem

    path = tmp_path / "p.json"
    path.write_text('{"format": "fourier-planner problem", "version": 1, "robot": "two-link"}')
    with pytest.raises(InvalidInputError, match=r"p.json' lacks 'q0' \(2 finite numbers"):
        load_problem(path)
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_problem(tmp_path / "none.json")
