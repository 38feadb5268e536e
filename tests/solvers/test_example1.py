"""The paper's Example 1: reproduce the cubic's cost, beat the simplex results, certify constraints."""

import numpy as np
import pytest

from planner import solve
from planner.model.paper import PAPER_COST, example1
from planner.nlp.program import NLP


@pytest.fixture(scope="module")
def results():
    return {case: solve(example1(case)) for case in ("state_constrained", "unconstrained", "free_time")}


def test_cubic_trajectory_costs_387_5():
    problem = example1("cubic")
    nlp = NLP(problem)
    smp = nlp.evaluate(nlp.initial_guess(), derivatives=False)
    cost = nlp.integrate((smp.tau**2).sum(axis=1), smp.duration)
    # The paper reports 387.5 to one decimal: +-0.1 is its rounding (Simpson on 101 samples is exact
    # to ~1e-6 here, checked against 1001 samples below).
    assert cost == pytest.approx(387.5, abs=0.1)
    fine = NLP(example1("cubic", samples=1001))
    smp = fine.evaluate(fine.initial_guess(), derivatives=False)
    assert fine.integrate((smp.tau**2).sum(axis=1), smp.duration) == pytest.approx(cost, abs=1e-4)


@pytest.mark.parametrize("case", ["state_constrained", "unconstrained", "free_time"])
def test_optimised_cases_cost_no_more_than_the_paper(results, case):
    res = results[case]
    assert res.success, res.message
    assert res.cost <= PAPER_COST[case]
    assert res.initial_cost == pytest.approx(387.5 if case != "free_time" else res.initial_cost, abs=0.1)
    assert res.cost < res.initial_cost


def test_known_optima(results):
    # Our SLSQP optima, reproduced by an independent Nelder-Mead run to 4 digits (benchmarks/):
    # the tolerance is the solvers' stopping accuracy, not a fit to the numbers.
    assert results["unconstrained"].cost == pytest.approx(97.488, rel=1e-4)
    assert results["state_constrained"].cost == pytest.approx(336.73, rel=1e-3)
    assert results["free_time"].cost == pytest.approx(12.186, rel=1e-4)


def test_every_case_stops_on_a_convergence_test_in_few_iterations(results):
    """11, 13 and 14 iterations measured. On one CPU the state-constrained case went on with 15
    failed line searches (damping raised to its limit) at its optimum, 26 in all: the steps only
    removed a violation of 2e-12, within the feasibility tolerance, which the QP's own accuracy
    could not deliver; the core now calls that converged. 20 leaves room for another CPU's path."""
    for case, res in results.items():
        assert res.message.startswith("converged:"), (case, res.message)
        assert res.nit <= 20, (case, res.nit)


def test_state_box_holds_on_a_dense_grid(results):
    res = results["state_constrained"]
    tr = res.trajectory
    t = np.linspace(tr.t0, tr.tf, 10 * (len(res.t) - 1) + 1)  # 10x the samples, from the closed form
    q = tr(t)
    lo, hi = np.minimum(tr.q0, tr.qf), np.maximum(tr.q0, tr.qf)
    # 1e-6 rad (0.00006 deg) is the constraint tolerance the solver certifies on this grid.
    assert np.all(q >= lo - 1e-6) and np.all(q <= hi + 1e-6)
    assert res.margins["state_box"] >= -1e-6
    # The unconstrained optimum leaves the box: the constraint is active, not decorative.
    free = results["unconstrained"].trajectory(t)
    assert (free < lo - 1e-2).any() or (free > hi + 1e-2).any()


def test_free_time_case_ends_at_its_upper_bound(results):
    res = results["free_time"]
    assert res.tf == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(res.trajectory(res.tf)[0], np.deg2rad([120, 60]), atol=1e-10)


def test_boundary_conditions_of_every_case(results):
    for res in results.values():
        tr = res.trajectory
        np.testing.assert_allclose(tr(tr.t0)[0], np.deg2rad([0, 30]), atol=1e-10)
        np.testing.assert_allclose(tr(tr.tf)[0], np.deg2rad([120, 60]), atol=1e-10)
        np.testing.assert_allclose(tr(tr.t0, 1)[0], 0, atol=1e-10)
        np.testing.assert_allclose(tr(tr.tf, 1)[0], 0, atol=1e-10)


def test_nelder_mead_reaches_the_same_unconstrained_optimum():
    res = solve(example1("unconstrained", samples=51), method="nelder-mead")
    ref = solve(example1("unconstrained", samples=51))
    assert res.success and ref.success
    # The simplex stalls in the flat valley around the optimum: it lands within 0.1% of SLSQP's
    # optimum (and far below the paper's 122.9), never below it by more than round-off.
    assert res.cost == pytest.approx(ref.cost, rel=1e-3)
    assert res.cost >= ref.cost - 1e-6
    assert res.cost < PAPER_COST["unconstrained"]
    assert res.nfev > 20 * ref.nfev


def test_unconverged_solve_says_so():
    res = solve(example1("unconstrained"), maxiter=2)
    assert not res.success
    assert res.status == "max_iterations"
    with pytest.raises(Exception, match="max_iterations"):
        res.raise_for_status()
