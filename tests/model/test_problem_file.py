# ruff: noqa: E501 - long expected error messages read better unbroken
"""Problem files (TOML/JSON): every error class names its key path, random documents, the shipped examples."""

import contextlib
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import solve
from planner.cli import main
from planner.exceptions import InvalidInputError
from planner.model.problem_toml import TOP_KEYS, parse_problem, read_problem_file

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "problems").glob("*.toml"))
BASE = {"robot": "two-link", "degrees": True, "q0": [0, 30], "qf": [120, 60], "tf": 1.0}


@pytest.mark.parametrize(
    "change, message",
    [
        ({"limit": {}}, "p.toml: unknown key 'limit' (did you mean 'limits'?); allowed here: robot,"),
        ({"costs": {"efort": 1}}, "unknown key 'costs.efort' (did you mean 'effort'?)"),
        (
            {"limits": {"velocity": "fast"}},
            'limits.velocity = "fast": must be true (URDF), false (none), a number > 0 [deg/s]',
        ),
        ({"limits": {"torque": [1, 2, 3]}}, "limits.torque = [1, 2, 3]: has 3 values; must be true (URDF)"),
        ({"limits": {"accel": -1}}, "limits.accel = -1: must be true (URDF)"),
        ({"limits": {"position": 2.0}}, "limits.position = 2.0: must be true or false"),
        (
            {"q0": [0, 30, 4]},
            "q0 = [0, 30, 4]: has 3 values; must be a list of 2 numbers, one per joint (joint1, joint2) [deg]",
        ),
        ({"q0": "zero"}, 'q0 = "zero": must be a list of 2 numbers'),
        ({"samples": 100}, "samples = 100: must be an odd whole number >= 3"),
        ({"terms": 1.5}, "terms = 1.5: must be a whole number >= 0"),
        ({"tf": 0}, "tf = 0: must be a finite number > 0 [s]"),
        ({"tf_max": 2.0}, "give tf (a fixed final time) or tf_max (a free one), not both"),
        ({"state_box": "yes"}, 'state_box = "yes": must be true or false'),
        ({"costs": {"effort": -1}}, "costs.effort = -1: must be a finite number >= 0"),
        (
            {"obstacles": [{"type": "sphere", "center": [1, 2, 3]}]},
            "obstacles[0]: obstacle (sphere) lacks radius",
        ),
        ({"goal": {"frame": "tip"}}, "missing key 'goal.position'"),
        (
            {"goal": {"frame": "tip", "position": [1, 2]}},
            "goal.position = [1, 2]: has 2 values; must be a list of 3",
        ),
        ({"via": [{"time": 0.5}]}, "via[0] needs exactly one of q (joint values) or position [m]"),
        ({"solver": {"maxiter": 0}}, "solver.maxiter = 0: must be a whole number >= 1"),
        ({"solver": {"maxiters": 10}}, "unknown key 'solver.maxiters' (did you mean 'maxiter'?)"),
        ({"robot": "nobot"}, "unknown robot 'nobot'"),
        ({"robot": 3}, "robot = 3: must be a robot name or URDF path"),
        ({"qd0": [1e4, 0], "limits": {"velocity": 90}}, "qd0[0] = 174.533 rad/s for joint 'joint1' exceeds"),
    ],
)
def test_every_error_names_the_key_and_what_is_allowed(change, message):
    doc = {**BASE, **change}
    if "tf_max" in change:
        doc["tf"] = 1.0
    with pytest.raises(InvalidInputError) as info:
        parse_problem(doc, "p.toml").build()
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith("p.toml: ")


def test_missing_required_keys():
    with pytest.raises(InvalidInputError, match="missing key 'robot'"):
        parse_problem({"q0": [0, 0]})
    with pytest.raises(InvalidInputError, match="missing key 'q0'"):
        parse_problem({"robot": "two-link"})


def test_degrees_are_converted_and_overrides_win():
    spec = parse_problem({**BASE, "limits": {"velocity": 90}})
    assert spec.fields["q0"] == pytest.approx([0.0, np.pi / 6])
    assert spec.fields["velocity_limits"] == pytest.approx(np.pi / 2)
    problem = spec.build({"tf_range": (0.01, 2.0)})
    assert problem.tf_range == (0.01, 2.0) and problem.tf == 2.0


def test_weight_flags_override_the_files_costs(tmp_path, capsys):
    spec = parse_problem({**BASE, "accel_weight": 0.5, "costs": {"accel": 0.5, "time": 2.0}})
    weights = spec.build({"accel_weight": 0.1, "time_weight": 0.0}).cost_weights
    assert weights["accel"] == 0.1 and weights["time"] == 0.0 and weights["effort"] == 1.0
    path = tmp_path / "p.toml"
    path.write_text('robot = "two-link"\nq0 = [0, 0]\nqf = [1, 1]\n[costs]\naccel = 0.5\n')
    assert main(["plan", str(path), "--accel-weight", "0.1", "--initial-guess-only", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cost_weights"]["accel"] == 0.1


def test_malformed_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("robot = ")
    with pytest.raises(InvalidInputError, match="is not valid TOML"):
        read_problem_file(bad)
    with pytest.raises(InvalidInputError, match="does not exist"):
        read_problem_file(tmp_path / "none.toml")


VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=True)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)
KEYS = st.sampled_from([*TOP_KEYS, "limits", "costs", "goal", "via", "obstacles", "solver", "nonsense"])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(KEYS, VALUES, max_size=8), st.booleans())
def test_random_documents_raise_only_invalid_input(doc, with_base):
    if with_base:
        doc = {**BASE, **doc}
        doc["robot"] = "two-link"
    with contextlib.suppress(InvalidInputError):
        parse_problem(doc, "random.toml").build()


@settings(max_examples=150, deadline=None)
@given(
    st.sampled_from(["limits", "costs", "goal", "solver"]),
    st.dictionaries(st.sampled_from(["position", "torque", "velocity", "accel", "jerk", "effort", "time", "frame",
                                     "rpy", "maxiter", "tol", "refine"]), VALUES, max_size=4),
)  # fmt: skip
def test_random_tables_raise_only_invalid_input(table, content):
    with contextlib.suppress(InvalidInputError):
        parse_problem({**BASE, table: content}, "random.toml").build()


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_each_shipped_example_solves(path):
    spec = read_problem_file(path)
    result = solve(spec.build(), **spec.solver)
    assert result.success, result.message
    if path.stem.startswith("example1"):
        expected = {"cubic": 387.49, "state_constrained": 336.74, "unconstrained": 97.49, "free_time": 12.19}
        # the dense-grid cost (sqp, main's default): within 1e-4 of the sample-grid optimum
        assert result.cost == pytest.approx(expected[path.stem.removeprefix("example1_")], abs=0.01, rel=1e-4)
    if path.stem == "panda_goal":  # an honest torque-limit case: the joint-2 limit binds
        assert result.margins["torque_limits"] < 1e-3 and result.margins["goal_position"] > -1e-6


def test_check_command(capsys):
    assert main(["check", str(ROOT / "examples/problems/ur5_obstacle.toml")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ok: ur5, 6 joints (shoulder_pan_joint,") and "obstacles" in out


def test_check_command_error_is_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text('robot = "two-link"\nq0 = [0, 0]\nqf = [1, 1]\n[limits]\nvelocity = "fast"\n')
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "limits.velocity" in err and "must be true (URDF)" in err


def test_unknown_method_names_the_key_and_suggests(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text('robot = "two-link"\nq0 = [0, 0]\nqf = [1, 1]\nmethod = "slsq"\n')
    for command in ("check", "plan"):
        assert main([command, str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert 'method = "slsq": must be one of ' in err and "slsqp" in err and "nelder-mead" in err
        assert "(did you mean 'slsqp'?)" in err


def test_plan_takes_a_problem_file_and_flags_override_it(tmp_path, capsys):
    path = ROOT / "examples/problems/example1_unconstrained.toml"
    assert main(["plan", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cost"] == pytest.approx(97.49, abs=0.01)
    assert main(["plan", str(path), "--tf-max", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["tf"] == pytest.approx(2.0)
    saved = tmp_path / "saved.json"
    assert main(["plan", str(path), "--terms", "1", "--save-problem", str(saved), "--json"]) == 0
    first = capsys.readouterr().out
    assert main(["plan", str(saved), "--json"]) == 0  # a saved Problem.save file
    assert capsys.readouterr().out.split('"solve_time_s"')[0] == first.split('"solve_time_s"')[0]
