"""A command line that talks: version, plain help, summaries with units, short repr, clear refusals."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robots
from planner import Problem, solve
from planner.cli import main
from planner.exceptions import InvalidInputError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE1 = ["two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees"]


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip().startswith("fourier-plan 0.")


def test_plan_help_is_plain_and_ends_with_examples_and_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    text = capsys.readouterr().out
    assert "``" not in text and ":class:" not in text and ":func:" not in text
    tail = text[text.index("examples:") :]
    assert tail.count("fourier-plan plan ") == 3
    assert "exit codes:" in tail and "2 bad input" in tail
    flat = " ".join(text.split())
    assert "degrees with --degrees" in flat[flat.index("--goal-rpy R P Y final") :][:200]


def test_top_level_help_is_plain(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "``" not in text and "check" in text and "export" in text and "retime" in text
    assert "exit codes: 0 success, 1 " in text and "print the version and exit" in text


def test_summary_has_units_and_shows_met_margins():
    robot = robots.load("ur5")
    res = solve(Problem(robot, [0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3],
                        tf=2.0, samples=25))  # fmt: skip
    text = res.summary()
    assert "N^2 m^2 s" in text
    rows = [
        line
        for line in text.splitlines()
        if line.startswith(("position_limits", "velocity_limits", "torque"))
    ]
    assert len(rows) == 3 and all(" met " in r for r in rows)
    assert "e-1" not in "".join(rows)  # no -1.3e-14: an active bound reads "active"
    short = repr(res)
    assert len(short.splitlines()) <= 4 and "success" in short and "tf=2 s" in short and "[" not in short


def test_robots_lists_fixed_base_arms_first_and_marks_floating_ones(capsys):
    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    floating = [i for i, line in enumerate(lines) if "floating base" in line]
    fixed = [i for i, line in enumerate(lines) if line and "floating base" not in line and ":" not in line]
    assert floating and fixed and max(fixed) < min(floating)
    assert any(line.split()[0] == "anymal" for line in lines[min(floating) :])
    assert "ur5" in [line.split()[0] for line in lines[: min(floating)] if line.split()]


def test_floating_base_is_refused_unless_welded():
    robot = robots.load("anymal")
    q0 = np.zeros(robot.n)
    with pytest.raises(InvalidInputError, match=r"floating base.*fixed_base=True"):
        Problem(robot, q0, q0 + 0.1, position_limits=False)
    problem = Problem(robot, q0, q0 + 0.1, position_limits=False, fixed_base=True)
    assert problem.fixed_base


def test_floating_base_refusal_on_the_command_line(capsys):
    args = ["plan", "go2", "--q0", *["0"] * 12, "--qf", *["0.1"] * 12, "--no-position-limits"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "floating base" in err and "--fixed-base" in err and err.count("\n") == 1


def test_missing_viz_extra_is_one_line(tmp_path):
    plan = tmp_path / "plan.json"
    assert main(["plan", *EXAMPLE1, "--out", str(plan)]) == 0
    code = (
        "import sys; sys.modules['matplotlib'] = None; sys.modules['meshcat'] = None\n"
        "from planner.cli import main\n"
        f"sys.exit(main(['plot', {str(plan)!r}, '--out', {str(tmp_path / 'f.png')!r}]))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "pip install 'fourier-planner[viz]'" in proc.stderr
    assert "Traceback" not in proc.stderr
