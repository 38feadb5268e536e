"""fourier-plan: JSON and human output, one-line errors with exit 2, failures with exit 1.

Most tests call ``planner.cli.main`` in-process; the real entry points (the installed
console script and ``python -m planner``) are run as subprocesses once each.
"""

import json
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from planner.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE1 = ["two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees"]


@dataclass
class Ran:
    """Exit code and captured output of one command line."""

    returncode: int
    stdout: str
    stderr: str


def subprocess_run(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "planner", *args], cwd=cwd, capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip


@pytest.fixture
def run(capsys):
    """``run(*args)``: planner.cli.main in-process, like the command line (argparse exits too)."""

    def call(*args: str) -> Ran:
        capsys.readouterr()
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 1
        out = capsys.readouterr()
        return Ran(code, out.out, out.err)

    return call


def test_plan_json_has_the_documented_fields(run):
    proc = run("plan", *EXAMPLE1, "--tf-max", "2", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("cost", "initial_cost", "tf", "status", "iterations", "solve_time_s", "joints"):
        assert key in out
    assert out["status"] == "success" and out["tf"] == pytest.approx(2.0) and out["cost"] < 20.7


def test_plan_human_summary_and_output_file(run, tmp_path):
    out = tmp_path / "plan.json"
    proc = run("plan", *EXAMPLE1, "--state-box", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    # 4 significant figures of the dense-grid cost (336.74 on the samples, 336.76 on the dense grid)
    assert "status success" in proc.stdout and re.search(r"cost 336\.[78] ", proc.stdout)
    doc = json.loads(out.read_text())
    assert doc["status"] == "success" and doc["cost"] < 341.8


def test_comma_separated_values_and_radians(run):
    proc = run("plan", "two-link", "--q0", "0,0.5", "--qf", "2,1", "--terms", "1", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["joints"] == ["joint1", "joint2"]


def test_console_script_is_installed():
    script = Path(sys.executable).parent / "fourier-plan"
    assert script.exists(), "make install puts the fourier-plan console script in the venv"
    proc = subprocess.run([str(script), "robots"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "two-link" in proc.stdout.split() and "ur5" in proc.stdout.split()


@pytest.mark.parametrize(
    "args, message",
    [
        (["plan", "nobot", "--q0", "0", "--qf", "1"], "unknown robot 'nobot'"),
        (["plan", "/no/such/arm.urdf", "--q0", "0", "--qf", "1"], "does not exist"),
        (["plan", "two-link", "--q0", "0", "--qf", "1", "2"], "q0 has 1 values; robot has 2"),
        (["plan", "ur5", "--q0", "0", "0", "0", "0", "0", "0", "--qf", "0", "0", "4", "0", "0", "0"],
         "outside its limits"),
        (["plan", *EXAMPLE1, "--tf", "0"], "tf must be"),
        (["plan", *EXAMPLE1, "--tf", "-1"], "tf must be"),
        (["plan", "two-link", "--q0", "0", "nan", "--qf", "1", "2"], "must be finite"),
        (["plan", *EXAMPLE1, "--terms", "-1"], "must be a whole number >= 0 or 'auto', got -1"),
        (["plan", *EXAMPLE1, "--samples", "10"], "odd whole number"),
        (["plan", "two-link", "--q0", "0", "x", "--qf", "1", "2"], "'x' is not a number"),
        (["plan", *EXAMPLE1, "--method", "simplex"], "invalid choice: 'simplex'"),
        (["plan", *EXAMPLE1, "--tf-max", "-2"], "--tf-max must be > 0"),
        (["plan", "two-link", "--qf", "1", "2"], "give --q0 (initial joint positions), or a problem file"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(run, args, message):
    proc = run(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert message in lines[0] and "Traceback" not in proc.stderr


def test_unconverged_plan_exits_1_and_writes_nothing(run, tmp_path):
    out = tmp_path / "plan.json"
    proc = run("plan", *EXAMPLE1, "--maxiter", "2", "--json", "--out", str(out))
    assert proc.returncode == 1
    assert json.loads(proc.stdout)["status"] == "max_iterations"
    assert "max_iterations" in proc.stderr
    assert not out.exists()
    proc = run("plan", *EXAMPLE1, "--maxiter", "2", "--out", str(out), "--accept-unconverged")
    assert proc.returncode == 0 and json.loads(out.read_text())["status"] == "max_iterations"


def test_save_problem_then_replay_it(run, tmp_path):
    path = tmp_path / "problem.json"
    proc = run("plan", *EXAMPLE1, "--save-problem", str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    from planner import solve
    from planner.io import load_problem

    assert solve(load_problem(path)).cost == json.loads(proc.stdout)["cost"]


def test_python_dash_m_planner_exits_2_with_one_line():
    """The real module entry point: a bad input is one line on stderr and exit code 2."""
    proc = subprocess_run("plan", *EXAMPLE1, "--tf", "0")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "tf must be" in lines[0] and "Traceback" not in proc.stderr
