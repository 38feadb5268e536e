"""Phase 1 (planner.solvers.feasibility): the least violation is certified on the dense grid too."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

import robots
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.model.paper import example1
from planner.model.result import Status
from planner.nlp.assembly import problem_constraints, problem_costs, problem_equalities
from planner.nlp.program import NLP
from planner.solvers.certify import violations
from planner.solvers.feasibility import diagnose, least_violation
from planner.solvers.outcome import Options, SolveContext

SHARE = 0.9  # velocity limits at this share of the cubic guess's peak: the guess violates them


def test_phase_one_adds_the_instants_between_points_until_the_dense_check_passes():
    """Example 1 with velocity limits below the cubic's peak: the first feasible iterate at the
    constraint points breaks the limit between two of them (with no refine round phase 1 says
    "infeasible", which is false); the refine rounds add those instants and end certified.
    (kinova with the state box was blamed so, velocity limits alone, by 6e-4 rad/s.)
    """
    base = example1("unconstrained")
    nlp = NLP(base)
    traj = nlp.trajectory(nlp.initial_guess())
    peak = np.abs(traj(np.linspace(traj.t0, traj.tf, 1001), 1)).max(axis=0)
    problem = replace(base, velocity_limits=SHARE * peak)
    nlp, constraints = NLP(problem), problem_constraints(problem)
    assert violations(nlp, nlp.initial_guess(), constraints)  # phase 1 has work to do
    outcomes = {}
    for refine in (0, 10):
        ctx = SolveContext(
            problem_costs(problem), constraints, problem_equalities(problem), Options("sqp", refine=refine),
            1.0, nlp.initial_guess(),
        )  # fmt: skip
        outcomes[refine] = least_violation(nlp, constraints, ctx)
    assert outcomes[0].status == Status.INFEASIBLE  # feasible at the points only
    assert violations(nlp, outcomes[0].x, constraints)
    assert outcomes[10].status == Status.SUCCESS
    assert not violations(nlp, outcomes[10].x, constraints)


def test_an_infeasible_verdict_names_the_basis_and_time_it_is_about():
    """bravo7 (0.5 rad/s velocity limits), a seeded move of the reliability benchmark: no K = 2
    plan in 2 s keeps the velocity limits, and the message says so, not that they cannot be met
    at all; K = 5 meets them, as the message suggests it may."""
    robot = robots.load("bravo7_no_ee")
    q0, qf = random_moves(robot, 2, 11)[1]
    res = solve(Problem(robot, q0, qf, tf=2.0))
    assert res.status == Status.INFEASIBLE
    assert "velocity_limits cannot be met even without the other constraints" in res.message
    assert "by a plan with K = 2 Fourier terms and tf = 2 s; more terms or a longer" in res.message
    assert solve(Problem(robot, q0, qf, tf=2.0, terms=5)).status == Status.SUCCESS


def _tight(share: float):
    """Example 1 with velocity limits at ``share`` of the cubic guess's peak, its NLP and constraints."""
    base = example1("unconstrained")
    nlp = NLP(base)
    traj = nlp.trajectory(nlp.initial_guess())
    peak = np.abs(traj(np.linspace(traj.t0, traj.tf, 1001), 1)).max(axis=0)
    problem = replace(base, velocity_limits=share * peak)
    return problem, NLP(problem), problem_constraints(problem)


def test_phase_one_and_the_diagnosis_stop_at_the_time_limit():
    """A deadline already past: phase 1 returns its start as "time_limit" instead of searching on,
    and the diagnosis of an infeasible point says the time limit cut it short instead of
    naming culprits it did not check (bravo7's infeasible move ran 49 s with a 30 s limit)."""
    problem, nlp, constraints = _tight(0.3)  # a third of the peak: no plan of this form meets them
    ctx = SolveContext(
        problem_costs(problem), constraints, problem_equalities(problem), Options("sqp"), 1.0,
        nlp.initial_guess(), deadline=time.perf_counter() - 1.0,
    )  # fmt: skip
    least = least_violation(nlp, constraints, ctx)
    assert least.status == Status.TIME_LIMIT and least.nit == 0
    assert (
        "time limit was reached while searching for a trajectory that meets every constraint" in least.message
    )
    message, nit, _ = diagnose(nlp, ctx, nlp.initial_guess())
    assert nit == 0
    assert "velocity_limits" in message and "the time limit ended the search for those that" in message
    untimed = replace(ctx, deadline=None)
    verdict, _, _ = diagnose(nlp, untimed, least_violation(nlp, constraints, untimed).x)
    assert "velocity_limits cannot be met even without the other constraints" in verdict
