"""The peer benchmark's own parts: the shared evaluator, the chain URDFs, the peers' set-ups.

Small and fast: correctness only (bench_peers.py does the timing). The Crocoddyl test
runs only where benchmarks/.venv-peers exists (``make bench`` builds it).
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pinocchio as pin
import pytest

import robots
from benchmarks.common.chain import chain_path, chain_urdf
from benchmarks.common.evaluate import Case, evaluate, evaluate_samples, grid, simpson, torques
from planner import Problem, Trajectory, solve

Q0, QF = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])  # the paper's Example 1


@pytest.fixture(scope="module")
def example1():
    problem = Problem(robots.load("two-link"), Q0, QF, tf=1.0, terms=2)
    return problem, Case.from_problem("example1", problem)


def cubic(case: Case) -> Trajectory:
    return Trajectory.cubic(case.t0, case.tf, case.q0, case.qf, case.qd0, case.qdf, 0)


def test_evaluator_reproduces_the_cubic_cost_of_example1(example1):
    _, case = example1
    ev = evaluate(case, cubic(case))
    assert ev.cost == pytest.approx(387.49, rel=1e-3)
    assert ev.objective == ev.cost  # no acceleration weight
    assert ev.final_error < 1e-12 and ev.start_q_error < 1e-12
    assert ev.worst_relative == 0.0 and ev.worst_kind == ""


def test_evaluator_agrees_with_the_planner_on_its_own_optimum(example1):
    problem, case = example1
    res = solve(problem)
    ev = evaluate(case, res.trajectory)
    assert ev.cost == pytest.approx(res.cost, rel=1e-4)  # 2001 vs 101 Simpson points
    assert ev.final_error < 1e-9


def test_evaluator_measures_each_limit_violation(example1):
    _, case = example1
    traj = cubic(case)
    t = grid(case, 201)
    q, qd, qdd = (traj(t, k) for k in range(3))
    tau = torques(case.robot, q, qd, qdd)
    peak_tau, peak_qd = np.abs(tau).max(axis=0), np.abs(qd).max(axis=0)
    limited = Case(
        **{
            **case.__dict__,
            "torque_limit": peak_tau - 1.0,
            "velocity_limit": np.array([np.inf, peak_qd[1] / 2]),
            "lower": np.array([-np.inf, Q0[1] + 0.1]),
            "upper": np.full(2, np.inf),
        }
    )
    ev = evaluate_samples(limited, t, q, qd, qdd)
    assert ev.violation["torque"] == pytest.approx(1.0)
    assert ev.violation["velocity"] == pytest.approx(peak_qd[1] / 2)
    assert ev.violation["position"] == pytest.approx(0.1)
    assert ev.relative_violation["velocity"] == pytest.approx(1.0)  # half over a limit of half the peak
    assert ev.worst_kind == "velocity"
    with pytest.raises(ValueError, match="evaluation grid"):
        evaluate_samples(limited, t + 1e-3, q, qd, qdd)


def test_simpson_is_exact_for_cubics():
    t = np.linspace(0.0, 2.0, 11)
    assert simpson(t**3 - t, t) == pytest.approx(2.0**4 / 4 - 2.0)


def test_chain_urdf_is_a_planar_chain_of_unit_links_without_limits(tmp_path):
    robot = robots.load(str(chain_path(5, tmp_path)))
    assert robot.n == 5 and chain_urdf(5).count("<joint ") == 5
    assert np.all(np.isinf(robot.effort_limit)) and np.all(np.isinf(robot.velocity_limit))
    assert np.all(np.isinf(robot.lower)) and np.all(np.isinf(robot.upper))
    assert [robot.model.inertias[i].mass for i in range(1, 6)] == [1.0] * 5
    q = np.random.default_rng(0).uniform(-1, 1, 5)
    gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    assert np.abs(gravity).max() < 1e-12  # joints about z: gravity along -z gives no torque


@pytest.mark.parametrize("spec", ["two-link", "chain3", "ur5"])
def test_symbolic_rnea_matches_pinocchio(spec, tmp_path):
    pytest.importorskip("casadi")
    from benchmarks.peers.casadi_rnea import check

    robot = robots.load(str(chain_path(3, tmp_path)) if spec == "chain3" else spec)
    assert check(robot) < 1e-10


def test_collocation_finds_the_example1_optimum(example1):
    pytest.importorskip("casadi")
    from benchmarks.peers.casadi_collocation import Collocation

    _, case = example1
    col = Collocation(case, intervals=50)
    res = col.solve(col.guess(cubic(case)))
    assert res.success
    ev = evaluate(case, col.trajectory(res))
    # Below K = 2's 97.49: collocation is not restricted to two Fourier terms.
    assert ev.cost == pytest.approx(96.90, abs=0.02)
    assert ev.cost == pytest.approx(res.objective, rel=1e-4)
    assert ev.final_error < 1e-9
    traj = col.trajectory(res)
    for k, values in enumerate((res.q, res.qd, res.u)):  # the reconstruction meets the nodes
        assert np.abs(traj(res.t, k) - values).max() < (1e-3 if k == 0 else 1e-9)


def test_torque_simulation_is_consistent_with_rnea(example1):
    from benchmarks.peers.crocoddyl_client import simulate

    _, case = example1
    us = np.random.default_rng(2).uniform(-5, 5, (10, 2))
    t, q, qd, qdd, applied = simulate(case, us, 201)
    assert t.shape == (201,) and np.array_equal(q[0], case.q0)
    assert np.abs(torques(case.robot, q, qd, qdd) - applied).max() < 1e-9
    with pytest.raises(ValueError, match="multiple"):
        simulate(case, us[:7], 201)


def test_crocoddyl_venv_keeps_gravity_and_solves_example1(example1):
    from benchmarks.peers import crocoddyl_client as croc

    python = croc.peers_python()
    if python is None:
        pytest.skip("no benchmarks/.venv-peers (make bench builds it)")
    check = subprocess.run(
        [str(python), str(croc.SCRIPT), "--gravity-check", "ur5"], capture_output=True, text=True, check=True
    )
    gravity = json.loads(check.stdout)
    assert gravity["max_abs_vs_aba_with_gravity"] < 1e-9 < gravity["max_abs_vs_aba_without_gravity"]
    _, case = example1
    answer = croc.run(croc.make_input(case, cubic(case), intervals=50, repeats=0))
    assert answer["converged"] and answer["model_check_max_abs_tau"] < 1e-9
    ev, replayed, consistency = croc.evaluate_answer(case, answer, 201)
    assert ev.cost == pytest.approx(96.9, abs=0.1) and ev.final_error < 1e-4
    assert replayed.cost == pytest.approx(ev.cost, rel=1e-3) and replayed.final_error < 1e-4
    assert consistency < 1e-9
    path = croc.state_path(case, answer)
    q, qd, a_start, a_end = croc.knot_states(case, answer)
    inner = np.linspace(case.t0, case.tf, 51)[1:] - 1e-7  # left limits at the knots
    knots = np.linspace(case.t0, case.tf, 51)
    assert np.abs(path(knots, 0) - q).max() < 1e-12 and np.abs(path(knots, 1) - qd).max() < 1e-9
    assert np.abs(path(knots[:-1], 2) - a_start).max() < 1e-6  # right limits at the knots
    assert np.abs(path(inner, 2) - a_end).max() < 1e-3


def test_crocoddyl_refuses_to_time_a_model_whose_dynamics_differ(example1):
    """The dynamics checks run before any timing: a model off by 1 N m is not solved at all."""
    from benchmarks.peers import crocoddyl_client as croc

    if croc.peers_python() is None:
        pytest.skip("no benchmarks/.venv-peers (make bench builds it)")
    _, case = example1
    payload = croc.make_input(case, cubic(case), intervals=20, repeats=0)
    payload["check"]["tau"] = (np.asarray(payload["check"]["tau"]) + 1.0).tolist()
    answer = croc.run(payload)
    assert answer["invalid"] and answer["model_check_max_abs_tau"] == pytest.approx(1.0)
    assert "solve_time_s" not in answer and "xs" not in answer


def test_peer_cases_say_what_the_peers_cannot_express():
    from benchmarks.peers.cases import NO_OBSTACLES, NOT_FIXED_TF, cases, fixed_time, peer_limitation

    named = dict(cases(quick=False))
    assert {"ex1-cubic", "ex1-unconstr", "ex1-state", "ex1-free-tf", "ur5", "panda", "ur5-sphere"} <= set(
        named
    )
    assert [n for n in named if n.startswith("chain")] == ["chain2", "chain4", "chain8", "chain16", "chain32"]
    assert peer_limitation("ex1-free-tf", named["ex1-free-tf"]) == NOT_FIXED_TF
    assert peer_limitation("ur5-sphere", named["ur5-sphere"]) == NO_OBSTACLES
    assert peer_limitation("ur5", named["ur5"]) is None
    fixed = fixed_time(named["ex1-free-tf"], 1.7)
    assert not fixed.free_time and fixed.tf == 1.7
    assert Case.from_problem("x", fixed).tf == 1.7


def test_clearance_of_the_sphere_case_is_what_the_planner_kept():
    from benchmarks.peers.cases import cases, clearance

    problem = dict(cases(quick=False))["ur5-sphere"]
    res = solve(problem)
    assert res.status == "success"
    # The plan keeps 2 cm at its check points; between them on a 201-point grid a
    # mesh can come at most a fraction of a millimetre closer.
    assert clearance(problem, res.trajectory, 201) == pytest.approx(problem.clearance, abs=5e-4)
