"""Property: any one damage to a real file is refused in one line naming the file, writing nothing.

hypothesis (derandomized, a bounded number of examples) takes a real trajectory, obstacle
or problem file and damages it once: drops a key or a list element, changes a value's
JSON type, puts NaN or Infinity in a number, makes a list one longer, or truncates the
text. The API must raise InvalidInputError (never KeyError, ValueError, ...); the CLI
(``planner.cli.main`` in-process) must exit 2 with one line on stderr and leave neither
an output file nor a temporary file behind.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import InvalidInputError
from planner.cli import main
from planner.io import load_problem, load_result
from planner.model.obstacles import load_obstacles
from tests.reliability.helpers import leftovers

SETTINGS = settings(max_examples=60, derandomize=True, deadline=None, database=None)
TRAJECTORY_KEYS = ("robot", "joints", "t0", "tf", "cost", "initial_cost", "success", "status")
TRAJECTORY_KEYS += ("parameters", "t", "q", "qd", "qdd", "tau")
NULL_ALLOWED = {("cost",), ("initial_cost",)}  # null stands for an infinite cost there
OTHER_TYPES = ("x", 1, True, [], {}, None)


def paths(value: object, path: tuple = ()) -> Iterator[tuple]:
    """The path of ``value`` and of everything nested in it."""
    yield path
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        yield from paths(item, (*path, key))


def get(doc: object, path: tuple) -> object:
    for key in path:
        doc = doc[key]  # type: ignore[index]
    return doc


def same_type(a: object, b: object) -> bool:
    number = (int, float)
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool)
    if isinstance(a, number) and isinstance(b, number):
        return True
    return type(a) is type(b)


@st.composite
def damage(
    draw, doc: dict, targets: list[tuple], droppable: list[tuple], null_ok: set, others=OTHER_TYPES
) -> str:
    """The JSON text of ``doc`` damaged once at one of ``targets`` (or truncated).

    A retyped value becomes one of ``others`` of another JSON type (null not where ``null_ok``).
    """
    kind = draw(st.sampled_from(["drop", "retype", "nan", "longer", "truncate"]))
    text = json.dumps(doc, indent=1)
    if kind == "truncate":
        return text[: draw(st.integers(0, text.rindex("}")))]
    out = copy.deepcopy(doc)
    if kind == "drop":
        path = draw(st.sampled_from(droppable))
        del get(out, path[:-1])[path[-1]]  # type: ignore[union-attr]
        return json.dumps(out)
    if kind == "nan":
        numbers = [p for p in targets if p and not isinstance(get(doc, p), bool)]
        numbers = [p for p in numbers if isinstance(get(doc, p), (int, float))]
        path, bad = draw(st.sampled_from(numbers)), draw(st.sampled_from([math.nan, math.inf, -math.inf]))
    elif kind == "longer":
        path = draw(st.sampled_from([p for p in targets if isinstance(get(doc, p), list)]))
        items = get(doc, path)
        bad = [*items, copy.deepcopy(items[-1]) if items else 0.0]  # type: ignore[index]
    else:
        path = draw(st.sampled_from([p for p in targets if p]))
        old = get(doc, path)
        choices = [v for v in others if not same_type(v, old) and not (v is None and path in null_ok)]
        bad = draw(st.sampled_from(choices))
    get(out, path[:-1])[path[-1]] = bad  # type: ignore[index]
    return json.dumps(out)


def _cli(*args: object) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main([str(a) for a in args])
    return code, err.getvalue()


def _refused(call, path: Path) -> None:
    with pytest.raises(InvalidInputError) as info:
        call(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value), str(info.value)


def _cli_refused(folder: Path, output: str, *args: object) -> None:
    code, err = _cli(*args)
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("fourier-plan: error: "), err
    assert not (folder / output).exists() and leftovers(folder) == []


def _document(folder: Path, name: str) -> dict:
    return json.loads((folder / name).read_text())


@pytest.fixture(scope="module")
def trajectory(files) -> dict:
    return _document(files, "plan.json")


def test_any_damage_to_a_trajectory_file_is_refused(trajectory):
    targets = [p for p in paths(trajectory) if p and p[0] in TRAJECTORY_KEYS]

    @SETTINGS
    @given(damage(trajectory, targets, targets, NULL_ALLOWED))
    def check(text: str) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            path = folder / "plan.json"
            path.write_text(text)
            _refused(load_result, path)
            _cli_refused(folder, "fig.png", "plot", path, "--out", folder / "fig.png")
            _cli_refused(folder, "replay.html", "replay", path, "--html", folder / "replay.html")

    check()


def test_any_damage_to_an_obstacle_file_is_refused(files):
    doc = {"obstacles": _document(files, "obstacles.json")}
    targets = [p for p in paths(doc) if len(p) >= 2]
    droppable = [p for p in targets if len(p) == 3 and p[2] != "rpy"]  # a box's rpy is optional

    @SETTINGS
    @given(damage(doc, targets, droppable, set()))
    def check(text: str) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            path = folder / "obstacles.json"
            path.write_text(text)
            _refused(load_obstacles, path)
            plan = ("plan", "two-link", "--q0", "0", "0", "--qf", "1", "1", "--samples", "5")
            _cli_refused(folder, "plan.json", *plan, "--obstacles", path, "--out", folder / "plan.json")

    check()


def test_any_damage_to_a_problem_file_is_refused(files):
    doc = _document(files, "problem.json")
    droppable = [("robot",), ("q0",), ("qf",), ("format",), ("version",), ("joints", 0)]
    targets = [p for p in paths(doc) if p]

    # a limit may be true, a number or null, a vector null: only a string or an object is wrong everywhere
    @settings(SETTINGS, max_examples=40)
    @given(damage(doc, targets, droppable, set(), others=("x", {})))
    def check(text: str) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "problem.json"
            path.write_text(text)
            _refused(load_problem, path)

    check()
