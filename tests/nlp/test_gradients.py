"""Every analytic gradient against central finite differences, at seeded random points."""

import numpy as np
import pytest

import robots
from planner import Problem
from planner.nlp.assembly import problem_constraints
from planner.nlp.costs import Acceleration, Duration, Effort
from planner.nlp.program import NLP
from tests.constraint_cases import fd_jacobian

CASES = {
    "two-link fixed tf": ("two-link", dict(tf=1.0)),
    "two-link free tf": ("two-link", dict(tf=1.3, tf_range=(0.5, 2.0))),
    "two-link fixed accelerations": ("two-link", dict(tf=1.0, qdd0=[0.5, -1.0], qddf=[0.0, 2.0])),
    "ur5 gravity free tf": ("ur5", dict(tf=1.5, tf_range=(1.0, 3.0), state_box=True)),
    "kinova continuous joints": ("kinova", dict(tf=2.0)),
}
GOALS = {
    "two-link": ([0.0, 0.5], [2.0, 1.0]),
    "ur5": ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]),
    "kinova": ([0.0, 2.9, 1.3, -2.0, 1.4, 0.0], [0.5, 3.1, 1.6, -1.5, 1.7, 0.5]),
}


def random_point(nlp: NLP, rng: np.random.Generator) -> np.ndarray:
    x = nlp.initial_guess() + 0.2 * rng.normal(size=nlp.nx)
    if nlp.free_time:
        x[-1] = nlp.problem.tf
    return x


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    name, kwargs = CASES[request.param]
    robot = robots.load(name)
    q0, qf = GOALS[name]
    problem = Problem(robot, q0, qf, terms=2, samples=25, **kwargs)
    nlp = NLP(problem)
    return problem, nlp, random_point(nlp, np.random.default_rng(11))


def test_hot_path_coefficients_are_the_trajectory_s(case):
    # NLP.coefficients builds Y without a Trajectory (the evaluations' hot path): the same
    # numbers, bit for bit, for free final times and fixed boundary accelerations too.
    _, nlp, x = case
    T, Y = nlp.coefficients(x)
    traj = nlp.trajectory(x)
    assert traj.duration == T
    np.testing.assert_array_equal(Y, traj.coefficients())


def test_sample_jacobians(case):
    _, nlp, x = case
    smp = nlp.evaluate(x)
    for name in ("q", "qd", "qdd", "qddd", "tau"):
        numeric = fd_jacobian(lambda y, name=name: nlp.evaluate(y, derivatives=False).value(name), x)
        scale = max(1.0, np.abs(numeric).max())
        # Samples are smooth in x; central differences with h = 1e-6 are good to ~1e-7 relative.
        np.testing.assert_allclose(smp.jacobian(name), numeric, atol=1e-6 * scale, err_msg=name)


@pytest.mark.parametrize("term", [Effort(np.array([1.0])), Acceleration(0.3), Duration(2.0)], ids=str)
def test_cost_gradients(case, term):
    problem, nlp, x = case
    if isinstance(term, Effort):
        term = Effort(np.linspace(0.5, 1.5, problem.n))
    grad = term.gradient(nlp, nlp.evaluate(x))
    numeric = fd_jacobian(lambda y: term.value(nlp, nlp.evaluate(y, derivatives=False)), x)
    np.testing.assert_allclose(grad, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()))


def test_constraint_jacobians(case):
    problem, nlp, x = case
    for c in problem_constraints(problem):
        jac = c.jacobian(nlp.evaluate(x))
        numeric = fd_jacobian(lambda y, c=c: c.margins(nlp.evaluate(y, derivatives=False)), x)
        np.testing.assert_allclose(jac, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()), err_msg=c.name)
