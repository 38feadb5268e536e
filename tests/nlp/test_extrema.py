"""The check grid finds each constraint's worst value between the dense-grid points.

Checked against an independent grid 100x finer than the samples, at seeded trajectories
near the README's ur5 sphere case and near a torque-limited ur5 case (no solve needed:
what is tested is the search, whatever x it is given). The reported worst value must
never be above the fine grid's (the fine grid is a subset of the continuum) and may be
below it only by what a smooth margin can dip between two fine points.
"""

from __future__ import annotations

import numpy as np
import pytest

import robots
from planner import Problem, Sphere
from planner.nlp.assembly import problem_constraints
from planner.nlp.extrema import check_points
from planner.nlp.program import NLP
from planner.solvers.certify import check_samples
from tests.constraint_cases import OBSTACLE_CASE, OBSTACLE_SPHERE, UR5_Q0, UR5_QF


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


def _cases(ur5):
    _, q0, qf, kwargs = OBSTACLE_CASE
    sphere = Problem(ur5, q0, qf, samples=31, obstacles=[Sphere(**OBSTACLE_SPHERE)], **kwargs)
    torque = Problem(
        ur5, UR5_Q0, UR5_QF, tf=1.0, samples=31, torque_limits=[150, 60, 150, 28, 28, 28],
        accel_limits=8.0, jerk_limits=150.0,
    )  # fmt: skip
    return {"sphere": sphere, "torque": torque}


@pytest.mark.parametrize("case", ["sphere", "torque"])
def test_worst_values_between_grid_points_match_a_100x_grid(ur5, case):
    problem = _cases(ur5)[case]
    nlp = NLP(problem)
    constraints = problem_constraints(problem)
    rng = np.random.default_rng(7)
    x = nlp.initial_guess() + 0.05 * rng.standard_normal(nlp.nx)
    checked = check_samples(nlp, x, constraints)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=True)
    fine = nlp.evaluate_at(x, np.linspace(0.0, 1.0, 100 * (problem.samples - 1) + 1))
    for c in constraints:
        reported, on_fine, on_dense = c.worst(checked), c.worst(fine), c.worst(dense)
        scale = max(1.0, abs(on_fine))
        # Never optimistic: the fine grid's points are instants of the same trajectory.
        assert reported <= on_fine + 1e-9 * scale, c.name
        # Within what the margin can dip between fine points: h^2 max|f''| / 8 with h = 1e-3 / 3.
        m = c.margin_matrix(fine)
        dip = np.abs(np.diff(m, 2, axis=0)).max() / 8.0
        assert reported >= on_fine - dip - 1e-9 * scale, c.name
        assert reported <= on_dense + 1e-12 * scale, c.name


def test_kinematic_extrema_are_roots_of_the_next_derivative(ur5):
    problem = _cases(ur5)["torque"]
    nlp = NLP(problem)
    constraints = [c for c in problem_constraints(problem) if c.kinematic_order is not None]
    assert {c.name for c in constraints} >= {"velocity_limits", "acceleration_limits", "jerk_limits"}
    x = nlp.initial_guess() + 0.05 * np.random.default_rng(3).standard_normal(nlp.nx)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=False)
    traj = nlp.trajectory(x)
    for c in constraints:
        s = check_points(nlp, x, [c], dense)
        assert s.size > 0
        nxt = traj(traj.t0 + traj.duration * s, c.kinematic_order + 1)  # (M, n)
        # Each point zeroes the next derivative of one bounded joint: the smallest |value|
        # over the joints is at rounding level relative to that derivative's size.
        size = np.abs(traj(traj.t0 + traj.duration * dense.s, c.kinematic_order + 1)).max()
        assert np.all(np.abs(nxt[:, c.bounded_joints()]).min(axis=1) <= 1e-9 * size), c.name


def test_check_samples_are_remembered_per_x(ur5):
    problem = _cases(ur5)["sphere"]
    nlp = NLP(problem)
    constraints = problem_constraints(problem)
    x = nlp.initial_guess()
    first = check_samples(nlp, x, constraints)
    assert check_samples(nlp, x, constraints) is first
    assert check_samples(nlp, x + 1e-3, constraints) is not first
