"""Damaged trajectory, problem and obstacle files: one line naming the file, the key, what is allowed.

Each damaged file differs from a real one (written by a real solve) in one place. The API
raises InvalidInputError; ``fourier-plan plot`` and ``replay --html`` exit 2 with that
line and write nothing (no figure, no HTML, no temporary file).
"""

from __future__ import annotations

import json
import math

import pytest

from planner import InvalidInputError
from planner.io import load_problem, load_result
from planner.model.obstacles import load_obstacles
from tests.reliability.conftest import SAMPLES
from tests.reliability.helpers import damaged, leftovers, one_error_line, write

N = SAMPLES


def _set(*path, value):
    def change(doc):
        for key in path[:-1]:
            doc = doc[key]
        doc[path[-1]] = value

    return change


def _drop(*path):
    def change(doc):
        for key in path[:-1]:
            doc = doc[key]
        del doc[path[-1]]

    return change


def _narrow_rows(doc):
    doc["q"] = [row[:1] for row in doc["q"]]


TRAJECTORY_CASES = {
    "no cost": (_drop("cost"), " lacks 'cost' (a finite number or null)"),
    "no status": (_drop("status"), " lacks 'status' (a non-empty string)"),
    "no success": (_drop("success"), " lacks 'success' (true or false)"),
    "no robot": (_drop("robot"), " lacks 'robot' (a non-empty string)"),
    "no parameters": (_drop("parameters"), " lacks 'parameters' (a JSON object)"),
    "row width": (
        _narrow_rows,
        f": 'q' must be {N} rows of 2 finite numbers ({N} samples x 2 joints), got 1 value(s) at q[0]",
    ),
    "missing row": (
        lambda d: d["tau"].pop(),
        f": 'tau' must be {N} rows of 2 finite numbers ({N} samples x 2 joints), got {N - 1} value(s)",
    ),
    "tf NaN": (_set("tf", value=math.nan), ": 'tf' must be a finite number > t0 = 0 [s], got nan"),
    "tf = t0": (_set("tf", value=0.0), ": 'tf' must be a finite number > t0 = 0 [s], got 0.0"),
    "tf string": (_set("tf", value="1.0"), ": 'tf' must be a finite number > t0 = 0 [s], got '1.0'"),
    "cost string": (_set("cost", value="abc"), ": 'cost' must be a finite number or null, got 'abc'"),
    "success string": (_set("success", value="yes"), ": 'success' must be true or false, got 'yes'"),
    "status number": (_set("status", value=3), ": 'status' must be a non-empty string, got 3"),
    "joints string": (
        _set("joints", value="joint1"),
        ": 'joints' must be a non-empty list of distinct joint names, got 'joint1'",
    ),
    "terms float": (
        _set("parameters", "terms", value=2.5),
        ": 'parameters.terms' must be a whole number >= 0, got 2.5",
    ),
    "q0 short": (
        _set("parameters", "q0", value=[0.0]),
        ": 'parameters.q0' must be 2 finite numbers (one per joint: joint1, joint2), got 1 value(s)",
    ),
    "a wrong shape": (
        _set("parameters", "a", value=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
        ": 'parameters.a' must be 2 rows of 2 finite numbers (2 joints x 2 terms), "
        "got 3 value(s) at parameters.a[0]",
    ),
    "t backwards": (
        lambda d: d["t"].reverse(),
        ": 't' must be at least 2 increasing times within [t0, tf] = [0, 1] s, got times from 1 to 0 s",
    ),
    "tau null": (
        _set("tau", 3, 1, value=None),
        f": 'tau' must be {N} rows of 2 finite numbers ({N} samples x 2 joints), got None at tau[3][1]",
    ),
    "margins string": (
        _set("margins", value={"torque_limits": "big"}),
        ": 'margins.torque_limits' must be a finite number or null, got 'big'",
    ),
    "starts row": (
        _set("starts", value=[{"index": 0, "status": "success"}]),
        " lacks 'starts[0].cost' (a finite number or null)",
    ),
    "extra obstacle number": (
        _set("extra", "obstacles", 1, value=3),
        ": 'extra.obstacles[1]' must be a JSON object, got 3",
    ),
    "extra obstacle radius": (
        _set("extra", "obstacles", 0, "radius", value=-1.0),
        ": 'extra.obstacles[0].radius' must be a finite number > 0 [m], got -1.0",
    ),
    "extra simulated width": (
        _set("extra", "simulated", value={"t": [0.0, 1.0], "q": [[0.0], [1.0]]}),
        ": 'extra.simulated.q' must be 2 rows of 2 finite numbers (one per joint: joint1, joint2), "
        "got 1 value(s) at extra.simulated.q[0]",
    ),
}


@pytest.fixture(scope="module")
def plan_doc(files) -> dict:
    return json.loads((files / "plan.json").read_text())


@pytest.mark.parametrize("case", TRAJECTORY_CASES)
def test_damaged_trajectory_file_api(case, plan_doc, tmp_path):
    change, message = TRAJECTORY_CASES[case]
    path = write(tmp_path / "plan.json", damaged(plan_doc, change))
    with pytest.raises(InvalidInputError) as info:
        load_result(path)
    text = str(info.value)
    assert text.startswith(f"trajectory file '{path}'") and text.endswith(message), text


@pytest.mark.parametrize("case", ["no cost", "row width", "tf NaN", "tf = t0", "terms float"])
def test_damaged_trajectory_file_cli(case, plan_doc, tmp_path, run):
    change, message = TRAJECTORY_CASES[case]
    path = write(tmp_path / "plan.json", damaged(plan_doc, change))
    for args, out in (
        (["plot", path, "--out", tmp_path / "fig.png"], "fig.png"),
        (["replay", path, "--html", tmp_path / "replay.html"], "replay.html"),
    ):
        ran = run(*args)
        assert ran.returncode == 2
        assert one_error_line(ran.stderr) == f"trajectory file '{path}'{message}"
        assert not (tmp_path / out).exists() and leftovers(tmp_path) == []


def test_not_a_trajectory_file(files, tmp_path, run):
    for text, message in (
        ('{"format": "fourier-planner trajectory"', "is not valid JSON"),
        ("[1, 2]", "is not a fourier-planner trajectory file (its 'format' must be"),
        ('{"format": "fourier-planner trajectory", "version": 7}', "has version 7; this library reads 1"),
    ):
        (tmp_path / "x.json").write_text(text)
        with pytest.raises(InvalidInputError, match=message.replace("(", r"\(")):
            load_result(tmp_path / "x.json")
        ran = run("plot", tmp_path / "x.json", "--out", tmp_path / "x.png")
        assert ran.returncode == 2 and message in one_error_line(ran.stderr)
    assert not (tmp_path / "x.png").exists() and leftovers(tmp_path) == []


OBSTACLE_CASES = {
    "stray number": ([{"type": "sphere", "center": [2, 2, 0], "radius": 0.1}, 3],
                     ": 'obstacles[1]' must be a JSON object, got 3"),
    "null entry": ({"obstacles": [None]}, ": 'obstacles[0]' must be a JSON object, got None"),
    "extra not an object": ({"extra": 3}, ": 'extra' must be a JSON object, got 3"),
    "unknown type": ([{"type": "cone"}],
                     ": 'obstacles[0].type' must be one of sphere, box, capsule, got 'cone'"),
    "no radius": ([{"type": "sphere", "center": [0, 0, 0]}],
                  " lacks 'obstacles[0].radius' (a finite number > 0 [m])"),
    "radius bool": ([{"type": "sphere", "center": [0, 0, 0], "radius": True}],
                    ": 'obstacles[0].radius' must be a finite number > 0 [m], got True"),
    "center string": ([{"type": "sphere", "center": [0, 0, "x"], "radius": 0.1}],
                      ": 'obstacles[0].center' must be 3 finite numbers [m], "
                      "got 'x' at obstacles[0].center[2]"),
    "box size": ([{"type": "box", "center": [0, 0, 0], "size": [1, 0, 1]}],
                 ": 'obstacles[0].size' must be 3 edge lengths > 0 [m], got [1.0, 0.0, 1.0]"),
    "capsule NaN": ([{"type": "capsule", "a": [0, 0, math.nan], "b": [0, 0, 1], "radius": 0.1}],
                    ": 'obstacles[0].a' must be 3 finite numbers [m], got nan"),
    "a number": (7, " must hold a list of obstacles, {\"obstacles\": [...]} or a trajectory file "
                    "with obstacles, got 7"),
}  # fmt: skip


@pytest.mark.parametrize("case", OBSTACLE_CASES)
def test_damaged_obstacle_file(case, tmp_path, run):
    document, message = OBSTACLE_CASES[case]
    path = write(tmp_path / "obstacles.json", document)
    with pytest.raises(InvalidInputError) as info:
        load_obstacles(path)
    assert str(info.value) == f"obstacle file '{path}'{message}"
    ran = run("plan", "two-link", "--q0", "0", "0", "--qf", "1", "1", "--obstacles", path,
              "--out", tmp_path / "plan.json")  # fmt: skip
    assert ran.returncode == 2 and one_error_line(ran.stderr) == f"obstacle file '{path}'{message}"
    assert ran.stdout == "" and not (tmp_path / "plan.json").exists()


def test_real_obstacle_files_still_load(files):
    assert len(load_obstacles(files / "obstacles.json")) == 3
    assert len(load_obstacles(files / "plan.json")) == 3  # a plan's extra.obstacles


PROBLEM_CASES = {
    "q0 string": (_set("q0", value="a"),
                  ": 'q0' must be 2 finite numbers (one per joint: joint1, joint2), got 'a'"),
    "no q0": (_drop("q0"), " lacks 'q0' (2 finite numbers (one per joint: joint1, joint2))"),
    "state_box string": (_set("state_box", value="yes"), ": 'state_box' must be true or false, got 'yes'"),
    "goal list": (_set("goal", value=[1]), ": 'goal' must be a JSON object, got [1]"),
    "obstacle number": (_set("obstacles", value=[3]), ": 'obstacles[0]' must be a JSON object, got 3"),
    "typo key": (lambda d: d.update(q_0=[0, 0]), ": unknown key 'q_0'; allowed: format, version, robot"),
    "robot null": (_set("robot", value=None), ": 'robot' must be a non-empty string, got None"),
    "unknown joint": (_set("joints", value=["elbow"]),
                      ": unknown joint 'elbow' for robot 'two-link'; its joints are: joint1, joint2"),
    "samples even": (_set("samples", value=20),
                     ": samples must be an odd whole number >= 3 (Simpson's rule), got 20"),
    "tf NaN": (_set("tf", value=math.nan), ": 'tf' must be a finite number > 0 [s], got nan"),
    "torque limit text": (_set("torque_limits", value=[1, "a"]),
                          ": 'torque_limits' must be 2 finite numbers, null for none (one per joint: "
                          "joint1, joint2), got 'a' at torque_limits[1]"),
    "via without q": (_set("via_points", value=[{"time": 0.5}]),
                      ": 'via_points[0]': a via point needs exactly one of q (joint values) or target "
                      "(a FrameTarget)"),
}  # fmt: skip


@pytest.mark.parametrize("case", PROBLEM_CASES)
def test_damaged_problem_file(case, files, tmp_path):
    change, message = PROBLEM_CASES[case]
    doc = json.loads((files / "problem.json").read_text())
    path = write(tmp_path / "problem.json", damaged(doc, change))
    with pytest.raises(InvalidInputError) as info:
        load_problem(path)
    text = str(info.value)
    assert "\n" not in text
    assert text.startswith(f"problem file '{path}'{message}"), text
