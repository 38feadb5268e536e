"""Reproduce the paper's Example 1 (two-link arm, control effort) and compare with its figures.

Run: python examples/paper_example1.py [--method sqp|slsqp|trust-constr|nelder-mead] (default: sqp)
"""

from __future__ import annotations

import argparse

import robots
from planner import solve
from planner.model.paper import CASE_TITLES, CASES, PAPER_COST, example1
from planner.nlp.assembly import problem_costs
from planner.nlp.program import NLP
from planner.solvers.dispatch import METHODS


def cubic_cost(problem) -> float:
    """Cost of the cubic polynomial trajectory, the paper's baseline and initial guess."""
    nlp = NLP(problem)
    smp = nlp.evaluate(nlp.initial_guess(), derivatives=False)
    return sum(term.value(nlp, smp) for term in problem_costs(problem))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default=METHODS[0], choices=METHODS)
    args = parser.parse_args()
    robot = robots.load("two-link")
    print("Example 1: two-link arm, q (0, 30) deg -> (120, 60) deg, K = 2, J = int(T1^2 + T2^2) dt")
    print(f"method: {args.method}\n")
    header = f"{'case':<30} {'paper J':>9} {'our J':>10} {'ratio':>7} {'tf [s]':>7} {'time [ms]':>10}  status"
    print(header)
    print("-" * len(header))
    for case in CASES:
        problem = example1(case, robot)
        if case == "cubic":
            cost, tf, ms, status = cubic_cost(problem), problem.tf, 0.0, "closed form"
        else:
            res = solve(problem, method=args.method)
            cost, tf, ms, status = res.cost, res.tf, res.solve_time_s * 1e3, res.status
        paper = PAPER_COST[case]
        print(
            f"{CASE_TITLES[case]:<30} {paper:>9.1f} {cost:>10.2f} {cost / paper:>7.3f} "
            f"{tf:>7.3f} {ms:>10.1f}  {status}"
        )
    print("\nratio < 1: cheaper than the paper's Nelder-Mead result (J in N^2 m^2 s).")


if __name__ == "__main__":
    main()
