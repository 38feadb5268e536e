"""The default solver ("sqp") against slsqp (and Nelder-Mead) on the targets of issue 10.

Run: OPENBLAS_NUM_THREADS=1 python benchmarks/bench_solver.py [--repeats 3] [--quick]
Prints one table (case, method, cost, status, iterations, time, speed-up over the
reference method, cost ratio) and writes benchmarks/results/solver.json with the
machine. Every case is solved by every method in the same process, one after the
other, so the ratios hold on a noisy machine; sqp times are the median of
``--repeats`` runs, slsqp and Nelder-Mead run once (seconds to minutes each).

Cases: the paper's Example 1 (unconstrained, K = 2); the README ur5 problem (URDF
limits on); a panda problem with the default limits; planar chains of 8, 16 and 32
unit links (robots.chain, no limits, K = 2, 101 samples, q from 0 to 0.4 rad each);
20 seeded random start/goal pairs for ur5 and for panda (q0 uniform within the
joint limits less 10 % of their span at each end, qf = q0 + a uniform step of at
most 1 rad per joint, clipped likewise; tf 2 s, default settings).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

import robots
from planner import Problem, solve
from planner.io import write_json_atomic
from planner.model.paper import example1

UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])
PANDA_MOTION = ([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8], [0.6, -0.2, 0.3, -1.6, 0.2, 1.9, 0.4])
CASADI_IPOPT_MS = 54.0  # issue 10: CasADi + IPOPT collocation on Example 1, solver call
CHAIN_FINAL_RAD = 0.4


def cases(quick: bool) -> list[tuple[str, Problem, list[str]]]:
    """(name, problem, methods to compare; the first is the reference for the ratios)."""
    out = [("example1 unconstrained K2", example1("unconstrained"), ["nelder-mead", "slsqp", "sqp"])]
    out.append(("ur5 README (limits)", Problem(robots.load("ur5"), *UR5_MOTION, tf=2.0), ["slsqp", "sqp"]))
    out.append(("panda (limits)", Problem(robots.load("panda"), *PANDA_MOTION, tf=2.0), ["slsqp", "sqp"]))
    for n in (8, 16) if quick else (8, 16, 32):
        chain = robots.load(f"chain-{n}")
        problem = Problem(chain, np.zeros(n), np.full(n, CHAIN_FINAL_RAD), tf=2.0, terms=2, samples=101)
        out.append((f"chain {n}", problem, ["slsqp", "sqp"]))
    return out


def random_pairs(name: str, count: int, seed: int) -> list[Problem]:
    """``count`` seeded start/goal pairs inside the joint limits (see the module docstring)."""
    robot = robots.load(name)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    lo, hi = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
    out = []
    for _ in range(count):
        q0 = rng.uniform(lo, hi)
        qf = np.clip(q0 + rng.uniform(-1.0, 1.0, size=q0.size), lo, hi)
        out.append(Problem(robot, q0, qf, tf=2.0))
    return out


def measure(problem: Problem, method: str, repeats: int) -> dict:
    times, res = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        res = solve(problem, method=method)
        times.append(time.perf_counter() - start)
    return {"method": method, "cost": res.cost, "status": str(res.status), "iterations": res.nit,
            "evaluations": res.nfev, "time_s": statistics.median(times), "runs": repeats}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="sqp runs per case (median)")
    parser.add_argument("--quick", action="store_true", help="no 32-link chain, 5 random pairs each")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "solver.json"))
    args = parser.parse_args()
    rows = []
    print(f"{'case':<26} {'method':<12} {'cost':>12} {'status':<20} {'nit':>4} {'time':>10} {'ratio':>8}")
    for name, problem, methods in cases(args.quick):
        reference = None
        for method in methods:
            row = {"case": name, **measure(problem, method, args.repeats if method == "sqp" else 1)}
            reference = reference or row
            row["speedup_vs_" + reference["method"]] = reference["time_s"] / row["time_s"]
            row["cost_ratio"] = row["cost"] / reference["cost"]
            rows.append(row)
            print_row(row, reference)
        if name.startswith("example1"):
            sqp = rows[-1]
            print(f"{'':<26} sqp vs CasADi+IPOPT ({CASADI_IPOPT_MS:.0f} ms): "
                  f"{CASADI_IPOPT_MS / 1e3 / sqp['time_s']:.1f}x faster")  # fmt: skip
    pairs = {}
    for robot in ("ur5", "panda"):
        problems = random_pairs(robot, 5 if args.quick else 20, seed=10)
        results = [solve(p) for p in problems]
        ok = sum(r.success for r in results)
        pairs[robot] = {"success": ok, "count": len(results), "statuses": [str(r.status) for r in results],
                        "median_time_s": statistics.median(r.solve_time_s for r in results),
                        "max_time_s": max(r.solve_time_s for r in results)}  # fmt: skip
        print(
            f"random pairs {robot:<13} sqp          {ok}/{len(results)} success, median "
            f"{pairs[robot]['median_time_s'] * 1e3:.0f} ms, max {pairs[robot]['max_time_s'] * 1e3:.0f} ms"
        )
    machine = {
        "platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
        "versions": {p: version(p) for p in ("numpy", "scipy", "pin", "daqp", "piqp")},
    }  # fmt: skip
    write_json_atomic({"machine": machine, "rows": rows, "random_pairs": pairs}, args.out)
    print(f"\nwrote {args.out}")


def print_row(row: dict, reference: dict) -> None:
    ratio = reference["time_s"] / row["time_s"]
    print(
        f"{row['case']:<26} {row['method']:<12} {row['cost']:>12.5f} {row['status']:<20} "
        f"{row['iterations']:>4} {row['time_s'] * 1e3:>8.1f}ms {ratio:>7.1f}x"
    )


if __name__ == "__main__":
    main()
