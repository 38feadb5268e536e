"""planner.solvers.sqp_core on small NLPs whose KKT points are known in closed form."""

from __future__ import annotations

import time

import numpy as np
import pytest

from planner.solvers.qp_subproblem import QP_BACKENDS
from planner.solvers.sqp_core import SQPOptions, SQPProblem, minimize_sqp

TARGET = np.array([1.0, 2.0])


def quadratic(inequalities=None, equalities=None, lower=None, upper=None) -> SQPProblem:
    """min |x - (1, 2)|^2: Gauss-Newton Hessian 2 I is exact."""

    def f(x):
        return float((x - TARGET) @ (x - TARGET))

    def derivatives(x):
        return f(x), 2.0 * (x - TARGET), 2.0 * np.eye(2)

    return SQPProblem(2, f, derivatives, inequalities, equalities, lower, upper)


def half_plane(x, jac):  # x0 + x1 <= 2, as g = 2 - x0 - x1 >= 0
    return np.array([2.0 - x[0] - x[1]]), (np.array([[-1.0, -1.0]]) if jac else None)


@pytest.mark.parametrize("qp", QP_BACKENDS)
def test_inequality_kkt_point(qp):
    # Projection of (1, 2) on x0 + x1 <= 2: (0.5, 1.5), exactly, with multiplier 1.
    out = minimize_sqp(quadratic(half_plane), np.zeros(2), SQPOptions(qp=qp))
    assert out.status == "success"
    np.testing.assert_allclose(out.x, [0.5, 1.5], atol=1e-8)
    assert out.violation <= 1e-9


def test_equality_on_a_circle():
    # Nearest point of the unit circle to (1, 2): (1, 2) / sqrt(5); curved, so several iterations.
    def circle(x, jac):
        return np.array([x @ x - 1.0]), (2.0 * x[None, :] if jac else None)

    out = minimize_sqp(quadratic(equalities=circle), np.array([1.0, 0.0]))
    assert out.status == "success"
    np.testing.assert_allclose(out.x, TARGET / np.sqrt(5.0), atol=1e-7)


def test_simple_bounds_are_kept():
    out = minimize_sqp(quadratic(lower=np.array([-np.inf, -1.0]), upper=np.array([0.25, 1.5])), np.zeros(2))
    assert out.status == "success"
    np.testing.assert_allclose(out.x, [0.25, 1.5], atol=1e-9)


def test_incompatible_rows_are_infeasible():
    def both(x, jac):  # x0 >= 1 and x0 <= 0
        return np.array([x[0] - 1.0, -x[0]]), (np.array([[1.0, 0.0], [-1.0, 0.0]]) if jac else None)

    out = minimize_sqp(quadratic(both), np.zeros(2))
    assert out.status == "infeasible"
    # The least worst violation is 1/2, at x0 = 1/2: the elastic QP finds it.
    assert out.violation == pytest.approx(0.5, abs=1e-6)


def test_callback_once_per_iteration_and_history():
    calls = []
    out = minimize_sqp(
        quadratic(half_plane), np.array([3.0, -4.0]), SQPOptions(callback=lambda *a: calls.append(a))
    )
    assert [c[0] for c in calls] == list(range(1, out.nit + 1))
    assert len(out.history) == out.nit


def test_deadline_in_the_past_stops_at_once_with_the_start():
    x0 = np.array([0.0, 0.0])  # feasible for the half plane
    out = minimize_sqp(quadratic(half_plane), x0, SQPOptions(deadline=time.perf_counter() - 1.0))
    assert out.status == "time_limit" and out.nit == 0
    np.testing.assert_array_equal(out.x, x0)


def test_iteration_limit_returns_a_feasible_point_no_worse_than_the_start():
    x0 = np.array([-3.0, -3.0])  # feasible, cost 41
    out = minimize_sqp(quadratic(half_plane), x0, SQPOptions(maxiter=1))
    assert out.status in ("max_iterations", "success")
    assert 2.0 - out.x.sum() >= -1e-9
    assert out.cost <= 41.0


def test_state_carries_the_secant_model_to_a_warm_start():
    out = minimize_sqp(quadratic(half_plane), np.array([3.0, -4.0]))
    again = minimize_sqp(quadratic(half_plane), out.x, SQPOptions(state=out.state))
    assert again.status == "success" and again.nit <= 2
    np.testing.assert_allclose(again.x, out.x, atol=1e-9)


def test_a_stalled_violation_is_a_local_minimum_of_it():
    """Less than 1 % off the worst violation over 50 iterations ends the run "infeasible"."""
    from planner.solvers.sqp_stops import STALL_WINDOW, stalled

    creeping = [(i, 1.0, 0.30 * (1.0 - 1e-4 * i), 0.1) for i in range(STALL_WINDOW + 1)]
    assert stalled(creeping, 1e-9)  # 0.5 % in 50 iterations
    assert not stalled(creeping[:-1], 1e-9)  # too few iterations to judge
    halving = [(i, 1.0, 0.30 * 0.98**i, 0.1) for i in range(STALL_WINDOW + 1)]
    assert not stalled(halving, 1e-9)  # 64 % off: still progressing
    feasible_once = [*creeping[:10], (10, 1.0, 0.0, 0.1), *creeping[11:]]
    assert not stalled(feasible_once, 1e-9)  # feasible within the window: not a stall
    hovering = [(i, 1.0 - 1e-3 * i, 2e-5, 0.1) for i in range(STALL_WINDOW + 1)]
    assert not stalled(hovering, 1e-9)  # a small violation while the cost falls: the penalty's business


def test_acceptable_level_needs_a_tiny_violation_and_no_cost_decrease():
    from planner.solvers.sqp_stops import acceptable

    assert acceptable(4.4e-8, 0.43, -1.5e-9, 0.0, 1e-8)  # the minimum-time arm at K = 12
    assert not acceptable(2e-7, 0.43, -1.5e-9, 0.0, 1e-8)  # 20x the tolerance: not acceptable
    assert not acceptable(4.4e-8, 0.43, -1e-3, 0.0, 1e-8)  # the model still predicts a decrease
