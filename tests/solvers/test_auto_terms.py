"""terms="auto" (paper section 5): add terms until J stops improving, every coefficient re-optimised."""

import itertools

import numpy as np
import pytest

from planner import InvalidInputError, solve
from planner.io import load_result
from planner.model.paper import example1
from planner.nlp.program import NLP
from planner.solvers.auto_terms import AutoTerms, predicted_decrease
from planner.solvers.dispatch import warm_start

TRUE_OPTIMUM = 96.90  # Example 1, unconstrained: K = 8 on 101 samples (issue 11), CasADi collocation agrees


@pytest.fixture(scope="module")
def auto101():
    return solve(example1("unconstrained"), terms="auto")


def test_example1_auto_reaches_the_true_optimum(auto101):
    res = auto101
    rows = res.cost_by_terms
    costs = [r.cost for r in rows]
    assert res.success, res.message
    assert [r.terms for r in rows] == list(range(1, len(rows) + 1))
    assert len(rows) <= 8
    assert all(r.status == "success" for r in rows)
    assert all(b <= a for a, b in itertools.pairwise(costs))  # J non-increasing in K
    assert costs[0] == pytest.approx(102.52, abs=0.01)  # K = 1
    assert costs[1] == pytest.approx(97.488, rel=1e-4)  # K = 2: the fixed-K default
    assert res.cost == pytest.approx(TRUE_OPTIMUM, rel=1e-3)  # within 0.1 %
    assert res.cost == min(costs) and res.trajectory.fourier_terms == rows[costs.index(min(costs))].terms
    assert res.initial_cost == pytest.approx(387.49, abs=0.01)  # the cubic guess, not a warm start
    assert res.solve_time_s == pytest.approx(sum(r.solve_time_s for r in rows))


def test_the_search_stops_once_the_relative_decrease_is_below_tol(auto101):
    costs = [r.cost for r in auto101.cost_by_terms]
    decreases = [(a - b) / a for a, b in itertools.pairwise(costs)]
    assert all(d >= 1e-4 for d in decreases[:-1])
    assert decreases[-1] < 1e-4 or len(costs) == 8
    coarse = solve(example1("unconstrained"), terms="auto", terms_tol=1e-2)
    # 102.52 -> 97.49 is -4.9 %, 97.49 -> 97.15 only -0.35 %: K = 3 is the last one tried.
    assert [r.terms for r in coarse.cost_by_terms] == [1, 2, 3]
    capped = solve(example1("unconstrained"), terms="auto", max_terms=3, terms_tol=0.0)
    assert [r.terms for r in capped.cost_by_terms] == [1, 2, 3]
    assert capped.trajectory.fourier_terms == 3


def test_the_plan_kept_is_converged_to_the_default_tolerance(auto101):
    # The K compared are solved loosely (SEARCH_FACTOR x terms_tol); the one kept is polished, or
    # solved at the default tolerance directly when J's decay predicted it to be the last (K = 7 here): either
    # way a default solve from it finds nothing left to gain beyond that tolerance.
    K = auto101.trajectory.fourier_terms
    again = solve(example1("unconstrained", terms=K), x0=auto101)
    assert again.success
    assert again.cost == pytest.approx(auto101.cost, rel=1e-9)
    assert again.nit <= 3


def test_the_next_decrease_is_extrapolated_geometrically():
    assert predicted_decrease([4e-3, 1e-3]) == pytest.approx(2.5e-4)
    assert predicted_decrease([1e-3, 2e-3]) == pytest.approx(2e-3)  # a slower decay: no less than the last
    assert predicted_decrease([0.0, 1e-3]) == pytest.approx(1e-3)


def test_one_more_term_keeps_the_trajectory_and_frees_every_coefficient(auto101):
    problem = example1("unconstrained", terms=auto101.trajectory.fourier_terms + 1)
    nlp = NLP(problem)
    x = warm_start(problem, nlp, auto101)  # a plan with one term fewer starts the solve
    tr = nlp.trajectory(x)
    t = np.linspace(0.0, 1.0, 57)
    np.testing.assert_allclose(tr(t), auto101.trajectory(t), atol=1e-12)
    np.testing.assert_array_equal(tr.a[:, -1], 0.0)
    again = solve(problem, x0=auto101)
    assert again.initial_cost == pytest.approx(auto101.cost, rel=1e-12)
    # Re-optimising all coefficients from there moves the earlier ones too (they are not frozen).
    assert np.abs(again.trajectory.a[:, :-1] - auto101.trajectory.a).max() > 1e-6
    # The solver's objective (the cost on the samples) does not rise; the reported cost (dense
    # grid) stays within the sample quadrature's own error at that plan.
    assert again.extra["cost_on_samples"] <= auto101.extra["cost_on_samples"] + 1e-9
    quadrature = abs(auto101.cost - auto101.extra["cost_on_samples"])
    assert again.cost <= auto101.cost + 2.0 * quadrature


def test_constraints_are_certified_at_every_terms_count():
    res = solve(example1("state_constrained", samples=51), terms="auto", max_terms=4)
    assert [r.status for r in res.cost_by_terms] == ["success"] * len(res.cost_by_terms)
    assert res.margins["state_box"] >= -1e-6
    assert res.cost < 336.74  # the K = 2 state-constrained optimum


def test_the_table_is_saved_and_loaded(auto101, tmp_path):
    auto101.save(tmp_path / "plan.json")
    back = load_result(tmp_path / "plan.json")
    assert back.cost_by_terms == auto101.cost_by_terms


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"terms": "auto", "max_terms": 0}, "max_terms must be a whole number >= 1, got 0"),
        ({"terms": "auto", "max_terms": -1}, "max_terms must be a whole number >= 1, got -1"),
        ({"terms": "auto", "terms_tol": -1e-3}, "terms_tol must be a finite number >= 0"),
        ({"terms": "many"}, "terms must be a whole number >= 0 or 'auto', got 'many'"),
    ],
)
def test_bad_settings_name_the_value(kwargs, text):
    with pytest.raises(InvalidInputError, match=text.replace("(", r"\(").replace(")", r"\)")):
        solve(example1("unconstrained", samples=25), **kwargs)


def test_auto_terms_settings_validate():
    assert AutoTerms().max_terms == 8 and AutoTerms().tol == 1e-4
    with pytest.raises(InvalidInputError, match="max_terms"):
        AutoTerms(max_terms=True)


def test_ur5_auto_closes_most_of_the_gap_to_collocation():
    """The README's ur5 move, URDF limits: K = 2 costs 857.64, CasADi+IPOPT collocation 711.31."""
    import robots
    from planner import Problem

    q0, qf = [0, -1.2, 1, -1.4, -1.5, 0], [0.6, -1, 0.8, -1.2, -1.3, 0.3]
    res = solve(Problem(robots.load("ur5"), q0, qf, tf=2.0), terms="auto", max_terms=6)
    costs = [r.cost for r in res.cost_by_terms]
    assert res.success and all(r.status == "success" for r in res.cost_by_terms)
    assert costs[1] == pytest.approx(857.64, abs=0.01)
    assert all(b <= a for a, b in itertools.pairwise(costs))
    assert res.cost == pytest.approx(730.72, abs=0.02) and res.trajectory.fourier_terms == 6
    assert (costs[1] - res.cost) / (costs[1] - 711.31) > 0.85  # 86.7 % of the gap closed
