"""terms = "auto" in problem files (TOML, the TOML schema as JSON, the saved problem): check, plan, batch."""

import json

import pytest

from planner import Problem, batch
from planner.cli import main
from planner.io import load_problem

TOML = """robot = "two-link"
degrees = true
q0 = [0, 30]
qf = [120, 60]
tf = 1
terms = "auto"
max_terms = 3
"""


@pytest.fixture
def auto_toml(tmp_path):
    path = tmp_path / "auto.toml"
    path.write_text(TOML)
    return path


def test_check_reports_terms_auto_and_its_settings(auto_toml, capsys):
    assert main(["check", str(auto_toml)]) == 0
    out = capsys.readouterr().out
    assert "K = auto (1..3, stop below 0.0001 relative decrease), 101 samples" in out


def test_plan_of_the_file_runs_terms_auto_and_flags_override_it(auto_toml, capsys):
    assert main(["plan", str(auto_toml), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["terms"] for r in doc["cost_by_terms"]] == [1, 2, 3]  # max_terms = 3 from the file
    assert doc["cost"] == pytest.approx(97.150, abs=1e-3)  # K = 3 (cost_by_terms of Example 1)
    assert main(["plan", str(auto_toml), "--max-terms", "2", "--json"]) == 0
    assert [r["terms"] for r in json.loads(capsys.readouterr().out)["cost_by_terms"]] == [1, 2]
    assert main(["plan", str(auto_toml), "--terms", "2", "--json"]) == 0  # a number replaces auto
    doc = json.loads(capsys.readouterr().out)
    assert doc["cost_by_terms"] == [] and doc["cost"] == pytest.approx(97.486, abs=1e-3)


def test_the_saved_problem_keeps_terms_auto(auto_toml, tmp_path, capsys):
    saved = tmp_path / "auto.json"
    assert main(["plan", str(auto_toml), "--save-problem", str(saved), "--initial-guess-only"]) == 0
    doc = json.loads(saved.read_text())
    assert (doc["terms"], doc["max_terms"], doc["terms_tol"]) == ("auto", 3, 1e-4)
    assert load_problem(saved).terms == 1  # the Problem starts the search at K = 1
    assert Problem.search_options(doc) == {"terms": "auto", "max_terms": 3, "terms_tol": 1e-4}
    capsys.readouterr()
    assert main(["check", str(saved)]) == 0
    assert "K = auto (1..3," in capsys.readouterr().out
    assert main(["plan", str(saved), "--json"]) == 0
    assert [r["terms"] for r in json.loads(capsys.readouterr().out)["cost_by_terms"]] == [1, 2, 3]
    (item,) = batch([doc], workers=1)  # batch runs the document's search too
    assert [r.terms for r in item.result.cost_by_terms] == [1, 2, 3]


def test_the_toml_schema_as_json_takes_terms_auto(tmp_path, capsys):
    path = tmp_path / "auto.json"
    path.write_text(json.dumps({"robot": "two-link", "q0": [0, 0.5], "qf": [2, 1], "terms": "auto",
                                "max_terms": 2}))  # fmt: skip
    assert main(["plan", str(path), "--json"]) == 0
    assert [r["terms"] for r in json.loads(capsys.readouterr().out)["cost_by_terms"]] == [1, 2]


@pytest.mark.parametrize(
    ("change", "text"),
    [
        (("max_terms = 3", "max_terms = 0"), "max_terms = 0: must be a whole number >= 1"),
        (('terms = "auto"', "terms = 2"), 'max_terms needs terms = "auto" (got terms = 2)'),
        (('terms = "auto"', 'terms = "many"'), 'terms = "many": must be a whole number >= 0 or "auto"'),
        (("max_terms = 3", "terms_tol = -1"), "terms_tol = -1: must be a finite number >= 0 [relative]"),
    ],
)
def test_bad_terms_settings_in_toml_are_one_line(tmp_path, capsys, change, text):
    path = tmp_path / "bad.toml"
    path.write_text(TOML.replace(*change))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize(
    ("change", "text"),
    [
        ({"terms_tol": -1}, "'terms_tol' must be a finite number >= 0 (relative), got -1"),
        ({"terms": 3}, "'max_terms' needs terms = \"auto\" (got terms = 3)"),
        ({"terms": "x"}, "'terms' must be a whole number >= 0 or \"auto\", got 'x'"),
    ],
)
def test_bad_terms_settings_in_a_saved_problem_are_one_line(auto_toml, tmp_path, capsys, change, text):
    saved = tmp_path / "auto.json"
    assert main(["plan", str(auto_toml), "--save-problem", str(saved), "--initial-guess-only"]) == 0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**json.loads(saved.read_text()), **change}))
    capsys.readouterr()
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1, err
