"""Honest cost: a Fourier count the sample grid cannot resolve is refused, and the cost is the dense one."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

import robots
from planner import InvalidInputError, Problem, solve
from planner.dynamics.inverse import inverse_dynamics
from planner.model.paper import example1
from planner.model.resolution import min_samples


@pytest.mark.parametrize(("terms", "samples"), [(60, 101), (5, 3), (3, 31), (2, 9)])
def test_unresolvable_terms_are_refused_in_one_line(terms, samples):
    robot = robots.load("two-link")
    with pytest.raises(InvalidInputError) as err:
        Problem(robot, [0, 0.5], [2, 1], terms=terms, samples=samples)
    text = str(err.value)
    assert "\n" not in text
    assert text.startswith(f"terms K = {terms} needs samples >= {8 * (terms + 1) + 1}")
    assert f"got samples = {samples}" in text


def test_min_samples_rule():
    assert [min_samples(k) for k in (0, 1, 2, 8, 60)] == [9, 17, 25, 73, 489]
    Problem(robots.load("two-link"), [0, 0.5], [2, 1], terms=8, samples=73)  # the boundary is allowed


def test_reported_cost_is_the_integral_of_the_closed_form():
    res = solve(example1("unconstrained", samples=51))
    t = np.linspace(res.trajectory.t0, res.trajectory.tf, 20001)
    robot = robots.load("two-link")
    tau = inverse_dynamics(robot, robot.model.createData(), *(res.trajectory(t, m) for m in range(3)))
    exact = simpson((tau**2).sum(axis=1), x=t)
    # The dense grid (500 intervals) integrates a smooth K = 2 integrand to ~1e-9 relative.
    assert res.cost == pytest.approx(exact, rel=1e-7)
    # The solver's own quadrature on 51 samples is off by 2e-4 here (and the optimum leans on
    # that error a little): within the 1 % that would be flagged, so no warning.
    assert res.extra["cost_on_samples"] == pytest.approx(exact, rel=1e-3)
    assert "cost_warning" not in res.extra


def test_auto_terms_stop_where_the_samples_stop_resolving():
    from planner import solve as plan

    res = plan(example1("unconstrained", samples=41), terms="auto", max_terms=8)
    assert [row.terms for row in res.cost_by_terms] == [1, 2, 3, 4]
    assert "samples = 41 resolve at most K = 4" in res.message
    assert "cost_warning" not in res.extra
