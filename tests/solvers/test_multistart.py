"""Seeded multi-start on a 3-link arm in a vertical plane, where the cubic start ends in a worse optimum."""

import numpy as np
import pytest

from planner import InvalidInputError, Problem, solve
from planner.io import load_result
from planner.nlp.program import NLP
from planner.solvers.multistart import BUDGET_FACTOR, MIN_BUDGET, start_vectors
from tests.solvers.conftest import Q0_DEG, QF_DEG  # the arm fixture's move


@pytest.fixture(scope="module")
def problem(arm):
    return Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5, terms=2)


@pytest.fixture(scope="module")
def serial(problem):
    return solve(problem, starts=8, seed=0, workers=1)


def test_the_best_of_eight_starts_beats_the_cubic_start(problem, serial):
    cubic = solve(problem)
    assert cubic.success and cubic.cost == pytest.approx(86.57, abs=0.01)
    assert serial.success
    assert len(serial.starts) == 8 and serial.starts[0].cost == pytest.approx(cubic.cost, rel=1e-12)
    assert serial.cost == pytest.approx(37.57, abs=0.01)  # another local optimum (sqp), 2.3x cheaper
    assert serial.cost < 0.5 * cubic.cost
    best = min(s.cost for s in serial.starts if s.status == "success")
    assert serial.cost == best
    ok = [s.cost for s in serial.starts if s.status == "success"]
    assert serial.starts_spread == pytest.approx(max(ok) - min(ok), rel=1e-12)
    assert serial.initial_cost == pytest.approx(cubic.initial_cost)


def test_the_same_seed_gives_the_same_plan_with_two_workers(serial, problem):
    parallel = solve(problem, starts=8, seed=0, workers=2)
    assert [(s.index, s.cost, s.status) for s in parallel.starts] == [
        (s.index, s.cost, s.status) for s in serial.starts
    ]
    np.testing.assert_array_equal(parallel.x, serial.x)


def test_start_vectors_are_seeded_and_keep_the_boundary_states(problem):
    a, b = start_vectors(problem, 5, seed=3), start_vectors(problem, 5, seed=3)
    assert a[0] is None
    for u, v in zip(a[1:], b[1:]):
        np.testing.assert_array_equal(u, v)
    other = start_vectors(problem, 5, seed=4)
    assert not np.array_equal(a[1], other[1])
    nlp = NLP(problem)
    for x in a[1:]:
        tr = nlp.trajectory(x)
        np.testing.assert_allclose(tr(np.array([0.0, 1.5])), np.deg2rad([Q0_DEG, QF_DEG]), atol=1e-12)
        assert np.abs(tr.a).max() > 1e-3  # really perturbed


def test_a_start_sent_as_its_seed_is_the_start_drawn_here(problem):
    """A worker draws x0 from the task's seed (run_start): the very vector start_vectors gives."""
    from planner.solvers.dispatch import solve as solve_one
    from planner.solvers.multistart import StartTask, run_start, start_draws

    draws = start_draws(4, seed=3)
    assert draws[0] is None
    x3 = start_vectors(problem, 4, seed=3)[3]
    sent = run_start(StartTask(problem.to_dict(), None, solve_one, options={"maxiter": 3}, draw=draws[3]))
    here = solve(problem, x0=x3, maxiter=3)
    assert sent.nit == here.nit == 3 and sent.initial_cost == here.initial_cost
    np.testing.assert_array_equal(sent.x, here.x)


def test_perturbed_starts_stay_inside_the_state_box(arm):
    boxed = Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5, terms=3, state_box=True)
    lo, hi = np.minimum(boxed.q0, boxed.qf), np.maximum(boxed.q0, boxed.qf)
    nlp = NLP(boxed)
    t = np.linspace(0, 1.5, 301)
    for x in start_vectors(boxed, 6, seed=0)[1:]:
        q = nlp.trajectory(x)(t)
        assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)


def test_starts_work_with_terms_auto(problem, tmp_path):
    res = solve(problem, starts=3, seed=1, workers=1, terms="auto", max_terms=3)
    assert len(res.starts) == 3 and res.cost_by_terms
    assert res.cost == min(s.cost for s in res.starts if s.status == "success")
    assert res.trajectory.fourier_terms == res.starts[[s.cost for s in res.starts].index(res.cost)].terms
    res.save(tmp_path / "plan.json")
    assert load_result(tmp_path / "plan.json").starts == res.starts


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"starts": 0}, "starts must be a whole number >= 1, got 0"),
        ({"starts": 2, "seed": -1}, "seed must be a whole number >= 0, got -1"),
        ({"starts": 2, "workers": 0}, "workers must be a whole number >= 1"),
        ({"starts": 2, "x0": np.zeros(12)}, "x0 is one start"),
    ],
)
def test_bad_settings_name_the_value(problem, kwargs, text):
    with pytest.raises(InvalidInputError, match=text):
        solve(problem, **kwargs)


@pytest.fixture(scope="module")
def fine(arm):
    """K = 3 on 201 samples: start 10 of seed 0 needs 83 iterations for the worst optimum, 104.77."""
    return Problem(arm, np.deg2rad(Q0_DEG), np.deg2rad(QF_DEG), tf=1.5, terms=3, samples=201)


def test_a_slow_start_stops_at_the_budget_for_any_number_of_workers(fine):
    one = solve(fine, starts=11, seed=0, workers=1)
    two = solve(fine, starts=11, seed=0, workers=2)  # start 1 runs beside the cubic, before the budget
    three = solve(fine, starts=11, seed=0, workers=3)  # starts 1 and 2 do
    for other in (two, three):
        assert [(s.cost, s.status) for s in one.starts] == [(s.cost, s.status) for s in other.starts]
        np.testing.assert_array_equal(one.x, other.x)
    assert one.starts[0].cost == pytest.approx(81.08, abs=0.01)
    assert one.cost == pytest.approx(25.81, abs=0.01)  # starts 2 and 9: not touched by the budget
    # The budget follows the cubic start's iteration count (whatever the solver needs for it).
    budget = max(MIN_BUDGET, BUDGET_FACTOR * solve(fine).nit)
    slow = one.starts[10]
    assert slow.status == "max_iterations" and f"iteration limit ({budget}) reached" in slow.message
    assert slow.cost > 104.76  # stopped at (not below) the worst optimum, 104.77, before converging
    assert [s.status for s in one.starts].count("max_iterations") == 1
    note = f"budget: {budget} iterations (2 x the cubic start's, at least 20), 1 stopped there, 0 of them"
    assert note in one.message


def test_a_budgeted_start_cheaper_than_the_best_is_finished(fine):
    from planner.solvers.dispatch import solve as solve_one
    from planner.solvers.executor import InProcessExecutor, Outcome
    from planner.solvers.multistart import StartTask, _resume

    xs = start_vectors(fine, 5, seed=0)
    cubic = solve(fine)  # 81.08, success
    stopped = solve(fine, x0=xs[4], maxiter=10)  # on its way to 27.99: already 64.62
    assert stopped.status == "max_iterations" and stopped.cost == pytest.approx(64.62, abs=0.01)
    worse = solve(fine, x0=xs[3], maxiter=5)  # 5 iterations in, above the best: left as it is
    assert worse.status == "max_iterations" and worse.cost > cubic.cost
    outcomes = [Outcome(0, cubic), Outcome(1, worse), Outcome(2, stopped)]
    task = StartTask(fine, None, solve_one)
    assert _resume(InProcessExecutor(), outcomes, 10, task) == 1
    assert outcomes[1].value is worse
    done = outcomes[2].value
    assert done.success and done.cost == pytest.approx(27.99, abs=0.01)
    assert done.nit > stopped.nit and done.solve_time_s > stopped.solve_time_s


def test_a_start_sent_before_the_budget_is_kept_only_under_it(fine):
    """Under the budget's iterations the full-limit run is the budgeted one; at or over it, it runs again."""
    from planner.solvers.executor import Outcome
    from planner.solvers.multistart import _budgeted

    xs = start_vectors(fine, 11, seed=0)
    quick, slow = solve(fine, x0=xs[1]), solve(fine, x0=xs[10])  # 22 and 83 iterations
    budget = 58
    assert quick.nit < budget <= slow.nit
    again = solve(fine, x0=xs[1], maxiter=budget)
    assert (again.cost, again.nit, again.status) == (quick.cost, quick.nit, quick.status)
    np.testing.assert_array_equal(again.x, quick.x)
    outcomes = [Outcome(1, quick), Outcome(2, slow), Outcome(3, None, "RuntimeError: boom")]
    assert [_budgeted(o, budget, "sqp") for o in outcomes] == [True, False, False]
    assert [_budgeted(o, None, "sqp") for o in outcomes] == [True, True, True]
    assert not _budgeted(outcomes[0], budget, "nelder-mead")  # its limit caps evaluations too: run again
