"""Performance indices (paper eq. 3): every term's gradient against finite differences, minimum time."""

import numpy as np
import pytest

import robots
from planner import FrameTarget, IntegralCost, Problem, TerminalCost, solve
from planner.exceptions import InvalidInputError
from planner.nlp.costs import (
    Acceleration,
    Duration,
    Effort,
    Energy,
    Jerk,
    Posture,
    Terminal,
    UserIntegral,
    UserTerminal,
)  # fmt: skip
from planner.nlp.program import NLP
from tests.constraint_cases import fd_jacobian

UR5_Q0 = [0.0, -1.2, 1.0, -1.4, -1.5, 0.0]
UR5_QF = [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


def _g(t, q, qd, qdd, tau):
    return (t * q[:, 0] * tau[:, 1]) ** 2 + (qd**2).sum(axis=1) + np.sin(qdd[:, 2])


def _g_partials(t, q, qd, qdd, tau):
    z = np.zeros_like(q)
    inner = t * q[:, 0] * tau[:, 1]
    dq, dtau, dqdd = z.copy(), z.copy(), z.copy()
    dq[:, 0] = 2 * inner * t * tau[:, 1]
    dtau[:, 1] = 2 * inner * t * q[:, 0]
    dqdd[:, 2] = np.cos(qdd[:, 2])
    return 2 * inner * q[:, 0] * tau[:, 1], dq, 2 * qd, dqdd, dtau


def _f(q, qd, tf):
    return np.sin(q).sum() * tf**2 + qd @ qd


TERMS = {
    "effort": lambda n: Effort(np.linspace(0.5, 1.5, n), 2.0),
    "energy": lambda n: Energy(1.5),
    "jerk": lambda n: Jerk(0.1),
    "accel": lambda n: Acceleration(0.3),
    "time": lambda n: Duration(2.0),
    "posture": lambda n: Posture(1.0, np.zeros(n)),
    "terminal": lambda n: Terminal(1.0, np.zeros(n), np.ones(n)),
    "user g, finite differences": lambda n: UserIntegral(IntegralCost(_g, 0.7, name="g")),
    "user g, given gradient": lambda n: UserIntegral(IntegralCost(_g, 0.7, name="g", gradient=_g_partials)),
    "user f, finite differences": lambda n: UserTerminal(TerminalCost(_f, 0.5, name="f")),
    "user f, given gradient": lambda n: UserTerminal(
        TerminalCost(_f, 0.5, name="f", gradient=lambda q, qd, tf: (np.cos(q) * tf**2, 2 * qd,
                                                                   2 * tf * np.sin(q).sum())))
}  # fmt: skip


@pytest.mark.parametrize("free_tf", [False, True], ids=["fixed tf", "free tf"])
@pytest.mark.parametrize("name", list(TERMS))
def test_cost_gradient_equals_finite_differences_on_ur5(ur5, name, free_tf):
    kwargs = dict(tf=1.3, tf_range=(1.0, 3.0)) if free_tf else dict(tf=1.5)
    problem = Problem(ur5, UR5_Q0, UR5_QF, terms=2, samples=25, **kwargs)
    nlp = NLP(problem)
    x = nlp.initial_guess() + 0.2 * np.random.default_rng(3).normal(size=nlp.nx)
    if free_tf:
        x[-1] = 1.3
    term = TERMS[name](problem.n)
    grad = term.gradient(nlp, nlp.evaluate(x))
    numeric = fd_jacobian(lambda y: term.value(nlp, nlp.evaluate(y, derivatives=False)), x)
    np.testing.assert_allclose(grad, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()))


def test_energy_smoothing_stays_within_its_documented_bound(ur5):
    problem = Problem(ur5, UR5_Q0, UR5_QF, tf=1.5, samples=41)
    nlp = NLP(problem)
    smp = nlp.evaluate(nlp.initial_guess(), derivatives=False)
    exact = nlp.integrate(np.abs(smp.tau * smp.qd).sum(axis=1), smp.duration)
    term = Energy()
    smoothed = term.unweighted(nlp, smp)
    assert exact - problem.n * term.smoothing * smp.duration <= smoothed <= exact


def test_cost_terms_are_reported_weighted_and_unweighted():
    robot = robots.load("two-link")
    problem = Problem(robot, [0.0, 0.5], [2.0, 1.0], tf=1.0, costs={"effort": 2.0, "jerk": 1e-3})
    res = solve(problem)
    assert set(res.cost_terms) == {"effort", "jerk"}
    for name, w in (("effort", 2.0), ("jerk", 1e-3)):
        assert res.cost_weights[name] == w
        assert res.cost_terms[name] == pytest.approx(w * res.cost_terms_unweighted[name], rel=1e-12)
    assert res.cost == pytest.approx(sum(res.cost_terms.values()), rel=1e-12)
    summary = res.summary_dict()
    assert summary["cost_terms_unweighted"]["jerk"] == pytest.approx(res.cost_terms_unweighted["jerk"])


def test_old_weight_fields_are_aliases_of_costs():
    robot = robots.load("two-link")
    a = Problem(robot, [0.0, 0.5], [2.0, 1.0], accel_weight=0.5, time_weight=2.0)
    b = Problem(robot, [0.0, 0.5], [2.0, 1.0], costs={"accel": 0.5, "time": 2.0})
    assert a.cost_weights == b.cost_weights
    assert b.accel_weight == 0.5 and b.time_weight == 2.0
    with pytest.raises(InvalidInputError, match=r"accel_weight = 0.1 and costs.accel = 0.5 disagree"):
        Problem(robot, [0.0, 0.5], [2.0, 1.0], accel_weight=0.1, costs={"accel": 0.5})
    with pytest.raises(InvalidInputError, match=r"unknown cost term 'efort' \(did you mean 'effort'\?\)"):
        Problem(robot, [0.0, 0.5], [2.0, 1.0], costs={"efort": 1.0})
    with pytest.raises(InvalidInputError, match="every cost weight is 0"):
        Problem(robot, [0.0, 0.5], [2.0, 1.0], costs={"effort": 0.0})


def test_minimum_time_with_torque_limits_beats_the_effort_plan_at_the_limits():
    robot = robots.load("two-link")
    limits = [40.0, 15.0]
    base = dict(tf=2.0, tf_range=(0.1, 2.0), terms=2, samples=51, torque_limits=limits)
    q0, qf = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])
    effort = solve(Problem(robot, q0, qf, **base))
    fastest = solve(Problem(robot, q0, qf, costs={"effort": 0.0, "time": 1.0}, **base))
    assert effort.success and fastest.success, (effort.message, fastest.message)
    assert fastest.tf < 0.8 * effort.tf
    # the dense check's worst torque margin is ~0: some joint rides its limit
    assert abs(fastest.margins["torque_limits"]) <= 1e-6 * max(limits)
    assert fastest.cost_terms == {"time": pytest.approx(fastest.tf)}


def test_user_terms_solve_like_the_builtin_effort():
    robot = robots.load("two-link")
    q0, qf = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])
    effort = IntegralCost(lambda t, q, qd, qdd, tau: (tau**2).sum(axis=1), name="my_effort")
    nothing = TerminalCost(lambda q, qd, tf: 0.0 * tf, weight=2.0, name="zero")
    problem = Problem(robot, q0, qf, tf=1.0, costs={"effort": 0.0}, custom_costs=[effort, nothing])
    res = solve(problem)  # finite-difference partials of the callables, chained exactly
    assert res.success, res.message
    assert res.cost == pytest.approx(97.49, abs=0.01)  # the paper's unconstrained case, our optimum
    assert set(res.cost_terms) == {"my_effort", "zero"} and res.cost_weights["zero"] == 2.0
    with pytest.raises(InvalidInputError, match="cannot be saved as JSON"):
        problem.to_dict()


@pytest.mark.parametrize("free_tf", [False, True], ids=["fixed tf", "free tf"])
@pytest.mark.parametrize("name", ["effort", "energy", "jerk", "accel", "time", "posture", "terminal"])
def test_gauss_newton_models_are_psd_and_exact_for_linear_squares(name, free_tf):
    robot = robots.load("two-link")
    kwargs = dict(tf=1.3, tf_range=(1.0, 3.0)) if free_tf else dict(tf=1.5)
    goal = FrameTarget("tip", [0.2, 0.5, 0.0])  # a free final configuration: posture/terminal move
    problem = Problem(robot, [0.0, 0.5], goal=goal, posture=[0.3, 0.3], terms=2, samples=25, **kwargs)
    nlp = NLP(problem)
    x = nlp.initial_guess() + 0.2 * np.random.default_rng(5).normal(size=nlp.nx)
    if free_tf:
        x[-1] = 1.3
    term = TERMS[name](problem.n)
    model = term.gauss_newton(nlp, nlp.evaluate(x))
    assert model.shape == (nlp.nx, nlp.nx)
    np.testing.assert_allclose(model, model.T, atol=1e-9 * max(1.0, np.abs(model).max()))
    assert np.linalg.eigvalsh(model).min() >= -1e-9 * max(1.0, np.abs(model).max())
    if name in ("jerk", "accel", "posture", "terminal") and not free_tf:  # quantities linear in x
        hessian = fd_jacobian(lambda y: term.gradient(nlp, nlp.evaluate(y)), x, h=1e-4)
        np.testing.assert_allclose(model, hessian, atol=1e-6 * max(1.0, np.abs(hessian).max()))
