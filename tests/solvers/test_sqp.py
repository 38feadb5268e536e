"""The default back-end "sqp": KKT points, determinism, progress, time limit, warm start, robustness."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robots
from planner import Problem, solve
from planner.exceptions import InvalidInputError
from planner.model.paper import example1
from planner.model.result import Status
from planner.solvers import METHODS

ROOT = Path(__file__).resolve().parents[2]
UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])
UR5_SLSQP_COST = 857.64  # issue 10: SLSQP's cost on the README ur5 problem (URDF limits on)


@pytest.fixture(scope="module")
def ur5_problem():
    return Problem(robots.load("ur5"), *UR5_MOTION, tf=2.0)


@pytest.fixture(scope="module")
def ur5_result(ur5_problem):
    return solve(ur5_problem)


def test_sqp_is_the_default_and_the_others_stay_selectable():
    assert METHODS[0] == "sqp"
    assert {"slsqp", "trust-constr", "nelder-mead"} <= set(METHODS)


def test_example1_reaches_slsqps_kkt_point():
    problem = example1("unconstrained")
    mine, theirs = solve(problem), solve(problem, method="slsqp")
    assert mine.success and mine.method == "sqp"
    assert mine.cost <= 97.49  # issue 10's target (slsqp: 97.4879)
    # The regulariser (1e-6 of the guess's cost, 282) moves the optimum by ~1e-6 relative
    # at most; the trajectories agree to a fraction of a degree.
    assert mine.cost == pytest.approx(theirs.cost, rel=1e-6)
    np.testing.assert_allclose(mine.q, theirs.q, atol=2e-3)


@pytest.mark.parametrize("terms", [4, 5, 8])
def test_example1_flat_valleys_converge(terms):
    # At these K the paper's basis is nearly redundant (cos and sin on half a period): the
    # sampled acceleration basis has singular values down to 1e-12 of the largest, and in
    # the raw coefficients sqp needed 155 iterations at K = 4 and hit its limit (500) at
    # K = 5 and 8. In whitened coordinates (planner.nlp.coordinates): 9 each.
    problem = example1("unconstrained", terms=terms, samples=8 * (terms + 1) + 1)
    result = solve(problem)
    assert result.success and result.nit <= 15
    # The solver's objective (the cost on the samples) at or below slsqp's (96.97605,
    # 96.87872, 96.89170 in 84-99 iterations); the dense-grid cost within 0.1 % of the
    # continuous optimum 96.90 at K = 5, 8 (at the fewest samples that resolve K the
    # sampled optimum sits up to 0.07 % below its dense value: 96.868 vs 96.934 at K = 8).
    assert result.extra["cost_on_samples"] <= {4: 96.97606, 5: 96.87873, 8: 96.89171}[terms]
    assert result.cost <= {4: 96.979, 5: 96.90 * 1.001, 8: 96.90 * 1.001}[terms]


def test_ur5_readme_problem_matches_slsqps_cost(ur5_result):
    assert ur5_result.success, ur5_result.message
    # No worse than SLSQP's 857.64 by more than 0.1 % (issue 10), and not suspiciously lower.
    assert UR5_SLSQP_COST * 0.999 <= ur5_result.cost <= UR5_SLSQP_COST * 1.001
    assert min(ur5_result.margins.values()) >= -1e-6


def test_same_result_bit_for_bit_run_after_run(ur5_problem, ur5_result):
    again = solve(ur5_problem)
    np.testing.assert_array_equal(again.x, ur5_result.x)
    assert again.nit == ur5_result.nit


SCRIPT = """
import sys, robots
from planner import Problem, solve
p = Problem(robots.load("ur5"), [0, -1.2, 1, -1.4, -1.5, 0], [0.6, -1, 0.8, -1.2, -1.3, 0.3], tf=2.0)
solve(p).save(sys.argv[1])
"""


def test_same_trajectory_with_one_and_two_blas_threads(tmp_path):
    files = []
    for threads in ("1", "2"):
        out = tmp_path / f"plan{threads}.json"
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads,
               "PYTHONPATH": str(ROOT)}  # fmt: skip
        subprocess.run([sys.executable, "-c", SCRIPT, str(out)], check=True, env=env, cwd=ROOT, timeout=300)
        files.append(json.loads(out.read_text()))
    a, b = files
    assert a["parameters"] == b["parameters"]  # the closed form, every digit
    assert a["tau"] == b["tau"] and a["cost"] == b["cost"]


def test_callback_once_per_iteration(ur5_problem, ur5_result):
    calls = []
    res = solve(ur5_problem, callback=lambda *a: calls.append(a))
    assert len(calls) == res.nit
    assert [c[0] for c in calls] == list(range(1, res.nit + 1))
    _, cost, violation, step = calls[-1]
    # the callback reports the solver's cost on the samples; the Result's is the dense-grid integral
    assert cost == pytest.approx(res.extra["cost_on_samples"], rel=1e-6) and violation <= 1e-6 and step >= 0.0


def test_time_limit_stops_cleanly_with_a_feasible_point(ur5_problem):
    res = solve(ur5_problem, time_limit=0.05)
    assert res.status == Status.TIME_LIMIT and not res.success
    # The cubic guess meets every row, so the best point meeting them all is at least as good;
    # certification had no time to finish: between samples it may still be off, by little.
    assert res.cost <= res.initial_cost
    assert res.margins["velocity_limits"] >= -0.05 and res.margins["torque_limits"] >= -1.0


def test_warm_start_from_a_result(ur5_problem, ur5_result):
    again = solve(ur5_problem, x0=ur5_result)
    assert again.success
    # Its certification points come along (the first round starts with them); the secant
    # model does not (it starts from Gauss-Newton), hence a few tail iterations.
    assert again.nit < ur5_result.nit
    assert set(ur5_result.extra["constraint_points"]) <= set(again.extra["constraint_points"])
    # no worse on the solver's own quadrature, to 1e-6 relative (the two end 1e-7 apart)
    assert again.extra["cost_on_samples"] <= ur5_result.extra["cost_on_samples"] * (1 + 1e-6)
    assert again.cost >= UR5_SLSQP_COST * 0.999


def test_warm_start_from_another_robots_result_is_refused(ur5_result):
    with pytest.raises(InvalidInputError, match="plan for ur5"):
        solve(example1("unconstrained"), x0=ur5_result)


def test_bad_time_limit_and_callback_are_refused():
    with pytest.raises(InvalidInputError, match="time_limit"):
        solve(example1("unconstrained"), time_limit=-1.0)
    with pytest.raises(InvalidInputError, match="callback"):
        solve(example1("unconstrained"), callback=3)


@pytest.mark.parametrize(("name", "delta"), [("ur5", 0.4), ("panda", 0.3), ("kinova", 0.3), ("z1", 0.3)])
def test_real_arms_need_no_accel_weight(name, delta):
    robot = robots.load(name)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q0 = 0.5 * (lo + hi) + 0.1 * (hi - lo) * np.sin(np.arange(robot.n))
    qf = np.clip(q0 + delta * np.cos(np.arange(robot.n)), lo, hi)
    res = solve(Problem(robot, q0, qf, tf=2.0))
    assert res.success, res.message
    assert res.cost < res.initial_cost


@pytest.mark.parametrize("n", [8, 16])
def test_planar_chains_converge_to_a_stationary_point(n):
    from planner.nlp.assembly import problem_costs
    from planner.nlp.program import NLP

    chain = robots.load(f"chain-{n}")
    problem = Problem(chain, np.zeros(n), np.full(n, 0.4), tf=2.0, terms=2)
    res = solve(problem)
    assert res.success, res.message
    # Stationary for the effort itself: the regulariser is re-weighted until it holds at most
    # SHARE_MAX (1e-4) of the cost, so the Newton decrement of the effort alone,
    # grad^T H^-1 grad (H its Gauss-Newton matrix plus the first regulariser's, which keeps
    # H well conditioned), is a small share of the cost.
    from planner.solvers.sqp import SHARE_MAX, regulariser

    nlp, costs = NLP(problem), problem_costs(problem)
    guess = nlp.evaluate(nlp.initial_guess())
    reg = regulariser(nlp, guess, costs)
    smp = nlp.evaluate(res.x)
    grad = sum(c.gradient(nlp, smp) for c in costs)
    hess = sum(c.gauss_newton(nlp, smp) for c in costs) + reg.gauss_newton(nlp, smp)
    assert float(grad @ np.linalg.solve(hess, grad)) <= 2 * SHARE_MAX * res.cost


def test_an_iteration_limit_ends_a_round_not_the_exchange(ur5_problem, ur5_result):
    """maxiter is per certification round: a round stopped by it is still checked and refined.

    With 8 iterations the first round ends at a point that is feasible on the samples but
    not between them; that point used to be dropped for the cubic guess (cost 3006.99,
    status failed). Now the next round resumes from it and converges to the default plan.
    """
    res = solve(ur5_problem, maxiter=8)
    assert res.status == "success", res.message
    assert res.cost == pytest.approx(ur5_result.cost, rel=1e-6)
    assert res.cost < 0.5 * res.initial_cost


def test_violations_between_points_halve_the_spacing_around_them():
    from planner.solvers.certify import bisected

    points = np.linspace(0.0, 1.0, 11)  # spacing 0.1
    worst = np.array([0.43])
    mids = bisected(points, worst, window=0.15, finest=0.01)
    # The intervals whose midpoints lie within 0.15 of 0.43: [0.3, 0.4], [0.4, 0.5], [0.5, 0.6].
    np.testing.assert_allclose(mids, [0.35, 0.45, 0.55])
    # Halving stops at the finest spacing: intervals of 2 x finest or less are left alone.
    fine = np.union1d(points, [0.42, 0.44])
    np.testing.assert_allclose(bisected(fine, worst, 0.15, 0.011), [0.35, 0.47, 0.55])
    assert bisected(points, np.empty(0), 0.15, 0.01).size == 0


def test_an_idle_torque_bound_sits_out_until_a_round_breaks_it(ur5_problem, ur5_result):
    """sqp leaves a torque bound far from its rows out of a round (no RNEA derivatives at the
    points the velocity limits added); when the round's plan breaks it, the round is discarded
    and the next one has its rows: the plan still meets it, at the cost the rows give at once.
    """
    from dataclasses import replace

    from planner.nlp.assembly import problem_constraints
    from planner.nlp.program import NLP
    from planner.solvers.certify import idle_dynamics

    nlp = NLP(ur5_problem)
    cubic = nlp.evaluate(nlp.initial_guess(), derivatives=False)
    idle = {
        c.name: idle_dynamics(c, cubic, np.zeros(c.columns, dtype=bool))
        for c in problem_constraints(ur5_problem)
    }
    assert idle == {"position_limits": False, "velocity_limits": False, "torque_limits": True}
    assert ur5_result.margins["torque_limits"] > 15.0  # never near: the README plan as before
    limits = ur5_problem.robot.effort_limit.copy()
    limits[3] = 10.0  # wrist 1: 0.25 N m at the cubic, 12.39 N m in the README plan
    tight = solve(replace(ur5_problem, torque_limits=limits))
    assert tight.status == "success", tight.message
    assert tight.margins["torque_limits"] >= -1e-6
    assert np.abs(tight.tau[:, 3]).max() == pytest.approx(10.0, abs=1e-5)  # it binds
    assert tight.cost == pytest.approx(858.99880, rel=1e-6)  # the same plan as with its rows from the start


@pytest.mark.parametrize("terms", [11, 12])
def test_minimum_time_converges_at_many_terms(terms):
    """bench_min_time's case: the two-link arm's joint 1 alone, |tau| <= 10 N m, 90 deg rest to rest, J = tf.

    Bang-bang is exact here, T* = 2 sqrt(theta I / L); a smooth series approaches it
    slowly (bench_min_time: 0.35 % above at K = 11, 0.30 % at K = 12). At K = 12 the last
    violation (4e-8 of the limit) was below what the amplified whitened directions let a
    step remove: the solve ended "failed" and returned an earlier point 3 % slower; it now
    ends at the acceptable level, certified by the dense check. At K = 11 the torque bound,
    idle at the 3 s guess, once sat out the round that found the fastest motion (tf stayed 3 s).
    """
    from benchmarks.bench_min_time import exact_time, run

    robot = robots.load("two-link", joints=["joint1"])
    t_star = exact_time(robot)[2]
    row = run(robot, "sqp", terms, 101, t_star)
    assert row["status"] == "success"
    assert row["torque_margin"] >= -1e-6
    assert t_star < row["tf"] < 1.004 * t_star
