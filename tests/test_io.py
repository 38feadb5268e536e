"""JSON trajectory files: documented keys, exact round trip, atomic writes, clear errors."""

import json

import numpy as np
import pytest

from planner import InvalidInputError, solve
from planner.io import load_result, save_result
from planner.paper import example1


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
