"""Benchmark: plans for simplified controllers (paper Example 2, eq. 18) on two-link and ur5.

Prints a table (case, J of the cubic plan, J of the optimised plan, ratio, worst final
and RMS errors, cost evaluations and simulations, solve time) and writes benchmarks/results/mismatch.json.

    python benchmarks/bench_mismatch.py [--quick]

``--quick`` caps each optimisation at 20 cost evaluations (a smoke run).
"""

from __future__ import annotations

import argparse
import platform
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy

import robots
from planner.io import to_json, write_json_atomic
from planner.model.problem import Problem
from planner.solvers.mismatch import solve_mismatch

RESULTS = Path(__file__).resolve().parent / "results" / "mismatch.json"
UR5_Q0_DEG = np.array([0.0, -60.0, 90.0, -120.0, -90.0, 0.0])
UR5_STEP_DEG = np.array([20.0, -20.0, 20.0, 0.0, 0.0, 0.0])


def cases() -> list[dict]:
    """The benchmark cases: the paper's two (two-link), the sensitivity vs finite differences, ur5."""
    two_link = robots.load("two-link")
    ur5 = robots.load("ur5")
    example2 = Problem(two_link, np.radians([0.0, 30.0]), np.radians([120.0, 60.0]), tf=1.0, terms=2)
    q0 = np.radians(UR5_Q0_DEG)
    ur5_move = Problem(ur5, q0, q0 + np.radians(UR5_STEP_DEG), tf=1.0, terms=2, samples=51)
    return [
        {"case": "two-link no coriolis", "problem": example2, "neglect": "coriolis"},
        {"case": "two-link no coriolis (finite diff.)", "problem": example2, "neglect": "coriolis",
         "options": {"gradient": "finite-difference", "rtol": 1e-10, "atol": 1e-12}},
        {"case": "two-link no coriolis+centrifugal", "problem": example2, "neglect": "coriolis,centrifugal"},
        {"case": "ur5 no coriolis", "problem": ur5_move, "neglect": "coriolis"},
        {"case": "ur5 no coriolis+centrifugal", "problem": ur5_move, "neglect": "coriolis,centrifugal",
         "options": {"maxiter": 100}},
        {"case": "ur5 no gravity", "problem": ur5_move, "neglect": "gravity", "options": {"maxiter": 60}},
    ]  # fmt: skip


def worst_deg(values: np.ndarray) -> float:
    return float(np.degrees(np.max(np.abs(values))))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="at most 20 cost evaluations per case")
    parser.add_argument("--out", type=Path, default=RESULTS, help="JSON results file")
    args = parser.parse_args(argv)

    header = (
        f"{'case':<38}{'J cubic':>10}{'J optimised':>13}{'ratio':>10}"
        f"{'final err [deg]':>18}{'RMS err [deg]':>16}{'evals':>6}{'sims':>6}{'time [s]':>10}  status"
    )
    print(header)
    print("-" * len(header))
    rows = []
    for case in cases():
        options = dict(case.get("options", {}))
        if args.quick:
            options["maxiter"] = min(options.get("maxiter", 20), 20)
        res = solve_mismatch(case["problem"], case["neglect"], **options)
        a, b = res.open_loop, res.closed_loop
        final = f"{worst_deg(a.final_error):.3g} -> {worst_deg(b.final_error):.3g}"
        rms = f"{worst_deg(a.rms_error):.3g} -> {worst_deg(b.rms_error):.3g}"
        print(
            f"{case['case']:<38}{a.cost:>10.4g}{b.cost:>13.4g}{res.reduction:>10.3g}"
            f"{final:>18}{rms:>16}{res.nfev:>6}{res.nsim:>6}{res.solve_time_s:>10.2f}  {res.status}"
        )
        rows.append({"case": case["case"], "options": options, **res.summary_dict()})
    document = {
        "benchmark": "mismatch",
        "description": "plans for simplified controllers, paper eq. (18): J of cubic vs optimised plan",
        "columns": "final/RMS errors are the worst joint, cubic -> optimised, in the JSON per joint",
        "quick": args.quick,
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "cases": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(to_json(document), args.out)
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
