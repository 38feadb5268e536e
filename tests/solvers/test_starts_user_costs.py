"""starts=N with Python cost callables on worker processes: module-level functions go, lambdas are refused."""

from dataclasses import replace

import numpy as np
import pytest

import planner
from planner import IntegralCost
from planner.exceptions import InvalidInputError
from planner.model.paper import example1
from tests.solvers.user_costs import speed_squared


def _problem(g) -> planner.Problem:
    return replace(example1("unconstrained", samples=31), custom_costs=(IntegralCost(g, 0.5, "speed"),))


def test_a_module_level_cost_function_runs_on_two_workers_as_here():
    here = planner.solve(_problem(speed_squared), starts=3, seed=1, workers=1)
    there = planner.solve(_problem(speed_squared), starts=3, seed=1, workers=2)
    assert [s.status for s in there.starts] == ["success"] * 3
    assert [s.cost for s in there.starts] == [s.cost for s in here.starts]
    np.testing.assert_array_equal(there.x, here.x)
    # the workers solved WITH the user term: it is in the cost, weighted 0.5
    assert set(there.cost_terms) == {"effort", "speed"}
    assert there.cost_terms["speed"] == pytest.approx(0.5 * there.cost_terms_unweighted["speed"])
    assert there.cost == pytest.approx(sum(there.cost_terms.values()))
    single = planner.solve(_problem(speed_squared))
    assert single.cost_terms["speed"] > 0 and there.cost <= single.cost + 1e-9  # start 0 is this solve


def test_a_lambda_is_refused_in_one_line_for_worker_processes():
    problem = _problem(lambda t, q, qd, qdd, tau: np.sum(qd**2, axis=1))
    with pytest.raises(InvalidInputError) as info:
        planner.solve(problem, starts=2, workers=2)
    text = str(info.value)
    assert text.startswith("the Python cost terms (speed) cannot be sent to worker processes (")
    assert "not a lambda or a nested function), or give workers=1" in text and "\n" not in text
    assert planner.solve(problem, starts=2, workers=1).success  # in this process it works
