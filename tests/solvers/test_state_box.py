"""The state box on real arms: certified plans, not "failed" or "infeasible" (the backoff taper).

A state box starts and ends on its bound (q0 and qf are its faces), so its margin next to
a fixed end grows from 0 like t^2 or t^3: the full backoff asked at points close to that
end could not be met, and 21 of 40 seeded ur5, panda, kinova and z1 moves ended "failed"
(returning the cubic guess) or "infeasible". The costs below are the local optima the
solver reaches (measured; rel 1e-3 leaves room for rounding on another CPU, far below the
gaps between the optima found and the cubic's cost).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import robots
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.model.result import Status
from planner.nlp.assembly import problem_constraints
from planner.nlp.path import TAPER_S
from planner.nlp.program import NLP
from planner.solvers.certify import violations
from planner.solvers.sqp_stops import ACCEPTABLE

CONVERGED = ("converged: stationary and feasible", "converged: no further decrease predicted")
CASES = [  # robot, seed of random_moves, pair, cost reached, the cost main returned before (status)
    ("ur5", 5, 0, 2216.644, 4351.276),  # "failed from a feasible start": the cubic guess
    ("panda", 7, 2, 1218.051, 1772.371),  # the same; then at the acceptable level (3e-8 over)
    ("kinova", 5, 0, 277.412, 368.484),  # "infeasible" (velocity and box "cannot be met together")
    ("z1", 7, 0, 121.999, 121.999),  # "failed": no step removed a violation of 7e-8
]


@pytest.mark.parametrize(("name", "seed", "pair", "cost", "before"), CASES)
def test_state_box_moves_are_certified(name, seed, pair, cost, before):
    robot = robots.load(name)
    q0, qf = random_moves(robot, pair + 1, seed)[pair]
    problem = Problem(robot, q0, qf, tf=2.0, state_box=True)
    res = solve(problem)
    assert res.status == Status.SUCCESS, res.message
    assert res.cost == pytest.approx(cost, rel=1e-3)
    assert res.cost <= before * (1 + 1e-3)
    nlp = NLP(problem)
    assert not violations(nlp, nlp.pack(res.trajectory), problem_constraints(problem))  # the dense check
    # Fully converged by either of the core's two tests (panda's move ends on the second since the
    # rows' products are summed per joint: one iteration more, the same cost to 4e-9), not at the
    # acceptable level: the two that stopped there (3e-8 and 7e-8 over) had QPs the solvers failed
    # on, with the elastic variable's bound as small (qp_subproblem).
    assert res.message in CONVERGED and ACCEPTABLE not in res.message


def test_backoff_tapers_next_to_fixed_ends_only():
    """Full backoff from TAPER_S on, (d / TAPER_S)^3 of it closer to a fixed end; a free end keeps it."""
    robot = robots.load("ur5")
    q0, qf = random_moves(robot, 1, 5)[0]
    problem = Problem(robot, q0, qf, tf=2.0, state_box=True, samples=201)
    nlp = NLP(problem)
    smp = nlp.evaluate(nlp.initial_guess(), derivatives=False)
    box = next(c for c in problem_constraints(problem) if c.name == "state_box")
    s = smp.s[1:-1]  # the solver's rows: the fixed boundary samples are left out
    share = box.solver_backoff(smp) / box.backoff()[None, :]
    d = np.minimum(s, 1.0 - s)
    np.testing.assert_allclose(share, np.minimum(d / TAPER_S, 1.0)[:, None] ** 3 * np.ones(box.columns))
    assert share[(d >= TAPER_S)].min() == 1.0 and share[d <= 0.5 * TAPER_S + 1e-12].max() <= 0.125 + 1e-12
    free_end = replace(box, fixed_end=False)
    late = free_end.solver_backoff(smp)[smp.s[1:] > 1 - TAPER_S]  # the last sample is a row now
    assert late.shape[0] == 2
    np.testing.assert_array_equal(late, np.broadcast_to(box.backoff(), late.shape))
