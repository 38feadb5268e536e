"""Solve time and cost of the paper's Example 1 cases and one ur5 problem, per method.

Run: python benchmarks/bench_example1.py [--repeats 5] [--skip-slow]
Prints a table and writes benchmarks/results/example1.json. Times are the median of
``--repeats`` runs for the gradient methods (Nelder-Mead: one run, it is slow), all
measured in the same process so the ratios are comparable on a noisy machine.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import robots
from planner import Problem, solve
from planner.io import write_json_atomic
from planner.model.paper import PAPER_COST, example1

UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])


def problems() -> dict[str, Problem]:
    two_link = robots.load("two-link")
    out = {case: example1(case, two_link) for case in ("state_constrained", "unconstrained", "free_time")}
    ur5 = robots.load("ur5")
    out["ur5 (tf 2 s, K 2, limits)"] = Problem(ur5, *UR5_MOTION, tf=2.0, terms=2)
    return out


def measure(problem: Problem, method: str, repeats: int) -> dict:
    times, res = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        res = solve(problem, method=method)
        times.append(time.perf_counter() - start)
    return {
        "method": method,
        "cost": res.cost,
        "initial_cost": res.initial_cost,
        "tf": res.tf,
        "status": res.status,
        "iterations": res.nit,
        "evaluations": res.nfev,
        "time_s": statistics.median(times),
        "runs": repeats,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-slow", action="store_true", help="no Nelder-Mead or trust-constr runs")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "example1.json"))
    args = parser.parse_args()
    methods = [("slsqp", args.repeats)]
    if not args.skip_slow:
        methods += [("trust-constr", 1), ("nelder-mead", 1)]
    rows = []
    for name, problem in problems().items():
        for method, repeats in methods:
            if method == "trust-constr" and name.startswith("ur5"):
                continue  # minutes on the ur5's hundreds of limit rows: not informative
            row = {"problem": name, "paper_cost": PAPER_COST.get(name), **measure(problem, method, repeats)}
            rows.append(row)
            print_row(row)
    print()
    print_ratios(rows)
    write_json_atomic(
        {"machine": platform.platform(), "python": platform.python_version(), "rows": rows}, args.out
    )
    print(f"\nwrote {args.out}")


def print_row(row: dict) -> None:
    paper = "" if row["paper_cost"] is None else f"{row['paper_cost']:.1f}"
    print(
        f"{row['problem']:<28} {row['method']:<13} paper {paper:>6}  cost {row['cost']:>10.4f}  "
        f"tf {row['tf']:.3f}  {row['time_s'] * 1e3:>9.1f} ms  nfev {row['evaluations']:>6}  {row['status']}"
    )


def print_ratios(rows: list[dict]) -> None:
    """Speed-up of slsqp over the other methods, per problem, with the cost difference."""
    for name in dict.fromkeys(r["problem"] for r in rows):
        mine = next(r for r in rows if r["problem"] == name and r["method"] == "slsqp")
        for other in (r for r in rows if r["problem"] == name and r["method"] != "slsqp"):
            ratio = other["time_s"] / mine["time_s"]
            delta = (mine["cost"] - other["cost"]) / other["cost"]
            print(
                f"{name:<28} slsqp vs {other['method']:<13} {ratio:>7.1f}x faster, "
                f"cost {'+' if delta >= 0 else ''}{100 * delta:.3f}% ({other['status']})"
            )


if __name__ == "__main__":
    main()
