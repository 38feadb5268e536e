"""solve(callback=..., time_limit=...) with the searches and the other back-ends."""

import pytest

from planner.exceptions import InvalidInputError
from planner.model.paper import example1
from planner.solvers.dispatch import solve


def test_callback_and_time_limit_are_sqp_only():
    for kwargs in ({"callback": print}, {"time_limit": 1.0}):
        with pytest.raises(InvalidInputError, match=r"callback and time_limit need method 'sqp'.*'slsqp'"):
            solve(example1("unconstrained"), method="slsqp", **kwargs)


def test_a_callback_does_not_go_to_other_processes():
    with pytest.raises(InvalidInputError, match="not with starts > 1 or a client"):
        solve(example1("unconstrained"), starts=2, workers=1, callback=print)


def test_terms_auto_numbers_the_iterations_of_all_its_solves():
    calls = []
    res = solve(example1("unconstrained"), terms="auto", max_terms=3, callback=lambda *a: calls.append(a))
    assert [c[0] for c in calls] == list(range(1, res.nit + 1))
    assert len(res.cost_by_terms) == 3
