"""Closed-loop plans for simplified controllers (paper Example 2, eq. 18) and the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.cli import main
from planner.dynamics.simplified import SimplifiedDynamics
from planner.exceptions import InvalidInputError
from planner.io import load_result
from planner.model.problem import Problem
from planner.solvers.mismatch import MismatchCost, MismatchObjective, solve_mismatch

DEG = np.pi / 180
ROOT = Path(__file__).resolve().parents[2]
EXAMPLE1 = ["two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees"]


def example2(samples: int = 51) -> Problem:
    """Paper Example 2: the Example 1 motion with tf = 1 s, K = 2."""
    robot = robots.load("two-link")
    return Problem(robot, np.array([0.0, 30.0]) * DEG, np.array([120.0, 60.0]) * DEG, tf=1.0, samples=samples)


@pytest.fixture(scope="module")
def no_coriolis():
    return solve_mismatch(example2(), "coriolis")


@pytest.fixture(scope="module")
def no_velocity_terms():
    # A budget of 25 cost evaluations (~5 s) already cuts J by ~1e3; the default 200 reaches ~3e4.
    return solve_mismatch(example2(), "coriolis,centrifugal", maxiter=25)


def test_sensitivity_jacobian_matches_finite_differences():
    problem = example2(samples=25)
    cost = MismatchCost(final_weight=100.0, rate_weight=0.1, final_rate_weight=1.0)
    model = SimplifiedDynamics(problem.robot, "coriolis")
    # Fixed-step RK4: the sensitivity equations integrated by the same RK4 are the exact
    # derivative of the discrete map, so only the differences' own error remains.
    objective = MismatchObjective(problem, model, cost, integrator="rk4", rk4_steps=200)
    x = objective.nlp.initial_guess() + np.random.default_rng(0).normal(scale=0.1, size=objective.nx)
    residuals, jacobian = objective.evaluate(x, jacobian=True)
    numeric = objective.finite_difference_jacobian(x, step=1e-5)
    np.testing.assert_allclose(residuals, objective.plain_residuals(x), rtol=0, atol=1e-12)
    # Central differences with h = 1e-5: truncation ~h^2 |r'''| ~ 1e-9 (observed ~2e-9
    # against entries up to ~5); 1e-7 relative to the largest entry leaves margin.
    assert np.max(np.abs(jacobian - numeric)) < 1e-7 * np.max(np.abs(jacobian))


def test_no_coriolis_plan_is_tracked(no_coriolis):
    res = no_coriolis
    assert res.success, res.message
    assert res.reduction >= 10.0  # the bar; in fact ~1e7
    # The paper: planned and actual curves coincide. 0.1 deg on a 120 deg motion is far
    # below a plot's line width (the default stop is sqrt(J/T) < 1e-3 rad = 0.06 deg).
    assert np.max(np.abs(res.simulation.error)) < 0.1 * DEG
    assert np.all(np.abs(res.closed_loop.final_error) < np.abs(res.open_loop.final_error) / 100)
    assert np.all(res.closed_loop.rms_error < res.open_loop.rms_error / 100)
    # Same boundary conditions as the cubic: the plan still starts and ends at rest.
    traj = res.trajectory
    np.testing.assert_allclose(traj(1.0)[0], np.array([120.0, 60.0]) * DEG, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj(1.0, 1)[0], 0.0, rtol=0, atol=1e-10)


def test_open_loop_errors_are_larger_when_more_is_neglected(no_coriolis, no_velocity_terms):
    a, b = no_coriolis.open_loop, no_velocity_terms.open_loop
    assert np.all(np.abs(a.final_error) > 1 * DEG)  # well above integration error (~1e-9 rad)
    assert np.all(np.abs(b.final_error) > np.abs(a.final_error))
    assert np.all(b.rms_error > a.rms_error)
    assert b.cost > a.cost


def test_no_velocity_terms_plan_is_tracked_better_but_not_perfectly(no_coriolis, no_velocity_terms):
    res = no_velocity_terms
    assert res.reduction >= 10.0
    assert np.all(np.abs(res.closed_loop.final_error) < np.abs(res.open_loop.final_error))
    assert np.all(res.closed_loop.rms_error < res.open_loop.rms_error)
    # The paper: with centrifugal terms also neglected a small difference remains.
    assert res.closed_loop.cost > no_coriolis.closed_loop.cost


def test_ur5_plan_for_a_controller_without_coriolis():
    ur5 = robots.load("ur5")
    q0 = np.array([0.0, -60.0, 90.0, -120.0, -90.0, 0.0]) * DEG
    qf = q0 + np.array([20.0, -20.0, 20.0, 0.0, 0.0, 0.0]) * DEG
    problem = Problem(ur5, q0, qf, tf=1.0, terms=2, samples=51)
    # Loose integration (rtol 1e-6: errors ~1e-7 rad) is plenty to steer J down from the
    # cubic's ~4 rad^2 s; the reported errors are re-simulated at 1e-9 / 1e-11.
    res = solve_mismatch(problem, "coriolis", rtol=1e-6, atol=1e-8, maxiter=15)
    assert res.reduction >= 10.0
    assert np.all(np.abs(res.closed_loop.final_error) <= np.abs(res.open_loop.final_error) + 1e-6)
    assert res.margins["position_limits"] > 0


def test_finite_difference_gradient_takes_the_same_steps():
    problem = example2(samples=25)
    fd = solve_mismatch(problem, "coriolis", gradient="finite-difference", maxiter=2, rtol=1e-9, atol=1e-11)
    sens = solve_mismatch(problem, "coriolis", maxiter=2)
    assert fd.gradient == "finite-difference"
    assert fd.reduction > 1.0
    # Both Jacobians agree to ~1e-6 relative, so the optimiser takes the same step: the
    # J it reaches agrees to 1e-4 relative (observed ~1e-8).
    assert fd.closed_loop.cost == pytest.approx(sens.closed_loop.cost, rel=1e-4)


def test_result_file_holds_plan_and_simulated_motion(no_coriolis, tmp_path):
    result = no_coriolis.to_result()
    assert result.cost == no_coriolis.closed_loop.cost
    assert result.initial_cost == no_coriolis.open_loop.cost
    model = SimplifiedDynamics(robots.load("two-link"), "coriolis")
    # tau holds what the simplified controller applies along the plan.
    np.testing.assert_allclose(result.tau, model.torques(result.q, result.qd, result.qdd), rtol=0, atol=1e-12)
    path = tmp_path / "plan.json"
    result.save(path)
    loaded = load_result(path)
    sim = loaded.extra["simulated"]
    assert sim["label"] == "actual (neglecting coriolis)"
    assert np.asarray(sim["q"]).shape == (len(sim["t"]), 2)
    assert np.asarray(sim["qd"]).shape == (len(sim["t"]), 2)
    np.testing.assert_allclose(sim["q"], no_coriolis.simulation.q, rtol=0, atol=0)
    assert loaded.extra["mismatch"]["neglect"] == ["coriolis"]


def test_bad_inputs_raise():
    problem = example2(samples=25)
    with pytest.raises(InvalidInputError, match="final_weight must be a finite number >= 0"):
        MismatchCost(final_weight=-1.0)
    with pytest.raises(InvalidInputError, match="unknown gradient 'adjoint'; allowed: sensitivity"):
        solve_mismatch(problem, "coriolis", gradient="adjoint")
    with pytest.raises(InvalidInputError, match="unknown effect 'friction'"):
        solve_mismatch(problem, "friction")
    free = Problem(problem.robot, problem.q0, problem.qf, tf_range=(0.5, 2.0), samples=25)
    with pytest.raises(InvalidInputError, match="fixed final time"):
        solve_mismatch(free, "coriolis")


def test_cli_json_reports_open_and_closed_loop(capsys, tmp_path):
    out = tmp_path / "mismatch.json"
    code = main(
        ["mismatch", *EXAMPLE1, "--neglect", "coriolis", "--samples", "25", "--json", "--out", str(out)]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    assert doc["neglect"] == ["coriolis"]
    assert doc["closed_loop"]["J"] < doc["open_loop"]["J"] / 10
    assert len(doc["open_loop"]["final_error_rad"]) == 2
    assert doc["weights"]["final"] == 100.0
    assert "simulated" in load_result(out).extra


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--neglect", "coriolis,friction"],
            "unknown effect 'friction' to neglect; allowed: coriolis, centrifugal",
        ),
        (["--neglect", ","], "--neglect needs at least one effect"),
        (["--neglect", "coriolis", "--tf-max", "2"], "needs a fixed final time"),
        (["--neglect", "coriolis", "--weight", "-1"], "final_weight must be"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(capsys, extra, message):
    code = main(["mismatch", *EXAMPLE1, *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("fourier-plan: error: ") and message in err
    assert err.count("\n") == 1


def test_example_script_runs():
    # The example as a user runs it, with a small budget to keep the suite fast.
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "paper_example2.py"), "--maxiter", "5", "--samples", "25"],
        capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "neglecting coriolis and centrifugal" in proc.stdout
    assert proc.stdout.count("J reduced") == 2
