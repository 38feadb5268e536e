"""plan --verbose / progress line / --time-limit / --warm-start: real solves, messages asserted."""

import io
import itertools
import json

import numpy as np
import pytest

from planner.cli import main
from planner.cli.progress import Progress
from planner.io import load_result
from planner.model.paper import example1
from planner.solvers.dispatch import solve

EXAMPLE1 = ["plan", "two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees", "--tf", "1"]
UR5 = ["plan", "ur5", "--q0", "0", "-1.2", "1", "-1.4", "-1.5", "0",
       "--qf", "0.6", "-1", "0.8", "-1.2", "-1.3", "0.3", "--tf", "2"]  # fmt: skip


def _run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _iteration_rows(err: str) -> list[list[str]]:
    lines = err.strip().splitlines()
    assert lines[0].split() == ["iter", "cost", "[N^2", "m^2", "s]", "worst", "violation", "[rel]",
                                "step", "[max", "|dx|]"]  # fmt: skip
    return [line.split() for line in lines[1:]]


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory):
    """Example 1 (unconstrained, K = 2) planned once, as a trajectory file."""
    path = tmp_path_factory.mktemp("plan") / "p.json"
    assert main([*EXAMPLE1, "--out", str(path)]) == 0
    return path


def test_verbose_prints_one_numbered_line_per_iteration(capsys):
    code, out, err = _run(capsys, *EXAMPLE1, "--verbose", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["status"] == "success"
    rows = _iteration_rows(err)
    assert [int(r[0]) for r in rows] == list(range(1, doc["iterations"] + 1))
    costs = [float(r[1]) for r in rows]
    # sqp's merit (J plus its tiny regulariser) descends with no constraints: J itself may rise
    # by what the regulariser gives back, ~1e-6 of J here (2e-10 seen).
    assert all(b <= a * (1.0 + 1e-6) for a, b in itertools.pairwise(costs))
    assert costs[-1] < 0.5 * costs[0]
    # the last iterate's cost on the 101 samples; the reported one is the dense-grid integral
    assert costs[-1] == pytest.approx(doc["cost"], rel=1e-3)
    assert all(float(r[2]) == 0.0 for r in rows)  # unconstrained: nothing to violate


def test_verbose_names_the_terms_of_a_cost_with_no_single_unit(capsys):
    code, _, err = _run(capsys, *EXAMPLE1, "--accel-weight", "0.1", "--verbose")
    lines = err.splitlines()
    assert code == 0 and lines[0] == "cost = 1 x effort [N^2 m^2 s] + 0.1 x accel [rad^2/s^3]"
    assert lines[1].split()[:3] == ["iter", "cost", "worst"]  # no unit in the column header
    assert "weighted sum" not in err


def test_a_short_solve_prints_nothing_on_stderr(capsys):
    code, out, err = _run(capsys, *EXAMPLE1)
    assert code == 0 and "status success" in out
    assert err == ""


def test_verbose_counts_on_across_the_terms_of_terms_auto(capsys):
    code, out, err = _run(capsys, *EXAMPLE1, "--terms", "auto", "--max-terms", "3", "--verbose", "--json")
    doc = json.loads(out)
    assert code == 0 and [r["terms"] for r in doc["cost_by_terms"]] == [1, 2, 3]
    assert [int(r[0]) for r in _iteration_rows(err)] == list(range(1, doc["iterations"] + 1))


def test_the_progress_line_of_a_log_is_a_few_lines():
    """Not a terminal: whole lines, at most one per interval; the solve's numbers are untouched."""
    stream = io.StringIO()
    problem = example1("unconstrained")
    with Progress(stream, label="solving (sqp)", unit="N^2 m^2 s", delay_s=0.0, log_interval_s=0.01) as p:
        res = solve(problem, callback=p.callback)
    lines = stream.getvalue().splitlines()
    assert p.lines == len(lines) >= 1 and "\r" not in stream.getvalue()
    assert all(line.startswith("fourier-plan: solving (sqp): ") for line in lines)
    assert p.last[0] == res.nit  # the last iteration reported is the solve's last
    np.testing.assert_array_equal(res.x, solve(problem).x)


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_on_a_terminal_is_rewritten_in_place_and_cleared():
    stream = _Terminal()
    with Progress(stream, delay_s=0.0, tty_interval_s=0.01) as p:
        solve(example1("unconstrained"), callback=p.callback)
    text = stream.getvalue()
    assert p.lines >= 1 and "\n" not in text and text.count("\r") >= p.lines
    assert text.endswith("\r") and text.rsplit("\r", 2)[-2].strip() == ""  # the line is blanked


def test_no_progress_line_before_the_delay_nor_when_quiet():
    for kwargs in ({"delay_s": 60.0}, {"delay_s": 0.0, "quiet": True}):
        stream = io.StringIO()
        with Progress(stream, log_interval_s=0.01, **kwargs) as p:
            solve(example1("unconstrained"), callback=p.callback)
        assert stream.getvalue() == "" and p.lines == 0


def test_time_limit_stops_with_its_status_and_still_writes_out(capsys, tmp_path):
    out = tmp_path / "limited.json"
    code, stdout, err = _run(capsys, *UR5, "--time-limit", "0.05", "--out", out, "--quiet")
    assert code == 1  # not converged
    assert "status time_limit" in stdout and f"wrote {out}" in stdout
    assert err.startswith("fourier-plan: plan time_limit:") and len(err.strip().splitlines()) == 1
    saved = load_result(out)
    assert saved.status == "time_limit" and not saved.success
    assert saved.cost < saved.initial_cost  # the best point found, better than the cubic guess


@pytest.mark.parametrize("value", ["0", "-1", "inf", "nan", "soon"])
def test_a_bad_time_limit_is_one_line(capsys, value):
    code, _, err = _run(capsys, *EXAMPLE1, "--time-limit", value)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "argument --time-limit: must be a" in err and "number of seconds > 0" in err


def test_terms_auto_stays_within_its_time_limit_as_one_search(capsys):
    """The limit covers the whole search: the K it interrupts ends it, the best K before is kept."""
    code, out, _ = _run(capsys, *EXAMPLE1, "--terms", "auto", "--time-limit", "0.01", "--json")
    doc = json.loads(out)
    rows = doc["cost_by_terms"]
    assert rows[-1]["status"] == "time_limit" and all(r["status"] == "success" for r in rows[:-1])
    if len(rows) == 1:  # K = 1 itself ran out of time: nothing converged
        assert code == 1 and doc["status"] == "time_limit"
    else:
        assert code == 0 and doc["status"] == "success"
        assert f"K = {len(rows)} ended time_limit" in doc["message"]


def test_warm_start_from_the_plan_converges_at_once_to_the_same_cost(capsys, plan_file):
    code, out, _ = _run(capsys, *EXAMPLE1, "--warm-start", plan_file, "--json")
    doc = json.loads(out)
    cold = load_result(plan_file)
    assert code == 0 and doc["status"] == "success"
    assert doc["initial_cost"] == pytest.approx(cold.cost, rel=1e-9)  # it starts where the plan ended
    assert doc["cost"] == pytest.approx(cold.cost, rel=1e-6)
    assert doc["iterations"] < cold.nit


def test_warm_start_from_a_plan_with_fewer_terms_starts_at_its_motion(capsys, plan_file):
    """A K = 2 plan starts a K = 3 solve: the same motion (new terms 0), then better."""
    code, out, _ = _run(capsys, *EXAMPLE1, "--warm-start", plan_file, "--terms", "3", "--json")
    doc = json.loads(out)
    cold = load_result(plan_file)
    assert code == 0 and doc["status"] == "success"
    assert doc["initial_cost"] == pytest.approx(cold.cost, rel=1e-12)  # the same trajectory, dense-integrated
    assert doc["cost"] < cold.cost - 0.1  # Example 1: K = 3 is 97.15, K = 2 97.49


@pytest.mark.parametrize(
    ("extra", "text"),
    [
        (
            ("--terms", "1"),
            "has K = 2 Fourier terms, this problem K = 1: give --terms 2 or more, or a plan with at most "
            "1 term",
        ),
        (("--terms", "auto"), "this problem K = 1 (--terms auto starts at K = 1)"),
        (("--tf-max", "2"), "has 12 decision variables, this problem 13: the free final time"),
        (("--starts", "2"), "--warm-start is one start; --starts N makes its own"),
    ],
)
def test_a_warm_start_that_does_not_fit_is_one_line(capsys, plan_file, extra, text):
    base = EXAMPLE1[:-2] if "--tf-max" in extra else EXAMPLE1  # a free final time: no --tf 1
    code, _, err = _run(capsys, *base, "--warm-start", plan_file, *extra)
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1, err


def test_a_warm_start_for_another_robot_says_both(capsys, plan_file):
    code, _, err = _run(capsys, *UR5, "--warm-start", plan_file)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "is a plan for robot two-link, this problem plans ur5: give a plan of the same robot" in err


@pytest.mark.parametrize(
    ("extra", "text"),
    [
        (("--verbose", "--method", "slsqp"), "--verbose needs --method sqp"),
        (("--time-limit", "1", "--method", "nelder-mead"), "--time-limit needs --method sqp"),
        (("--verbose", "--starts", "2"), "--verbose prints the iterations of one solve; --starts N"),
        (("--verbose", "--quiet"), "argument --quiet: not allowed with argument --verbose"),
    ],
)
def test_what_cannot_combine_is_one_line(capsys, extra, text):
    code, _, err = _run(capsys, *EXAMPLE1, *extra)
    assert code == 2 and text in err and len(err.strip().splitlines()) == 1, err


def test_starts_take_a_time_limit_per_start(capsys):
    code, out, _ = _run(capsys, *EXAMPLE1, "--samples", "31", "--starts", "2", "--workers", "1",
                        "--time-limit", "60", "--json")  # fmt: skip
    doc = json.loads(out)
    assert code == 0 and [s["status"] for s in doc["starts"]] == ["success", "success"]
