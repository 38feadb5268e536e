"""The default solver ("sqp") against slsqp, Nelder-Mead and CasADi+IPOPT on the targets of issue 10.

Run: OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_solver [--repeats 3] [--quick]
Prints one table (case, method, cost, status, iterations, time, speed-up over the
reference method, cost ratio) and writes benchmarks/results/solver.json with the
machine. Every case is solved by every method in the same process, one after the
other, so the ratios hold on a noisy machine; sqp times are the median of
``--repeats`` runs, split around the others' (repeats // 2 before them, the rest after), slsqp
and Nelder-Mead run once (seconds to minutes each). On
Example 1 the CasADi + IPOPT Hermite-Simpson collocation (benchmarks/peers, 100
intervals, from the cubic) is timed too: the median of ``--repeats`` solver calls
(its build, a few hundred ms, not counted), its own objective printed as the cost.
The chains' times give the fitted exponent p of time ~ n^p (least squares on logs).

Cases: the paper's Example 1 (unconstrained, K = 2); the README ur5 problem (URDF
limits on); a panda problem with the default limits; planar chains of 8, 16 and 32
unit links (robots.chain, no limits, K = 2, 101 samples, q from 0 to 0.4 rad each);
20 seeded random start/goal pairs for ur5 and for panda (q0 uniform within the
joint limits less 10 % of their span at each end, qf = q0 + a uniform step of at
most 1 rad per joint, clipped likewise; tf 2 s, default settings).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import robots
from benchmarks.common.machine import VERSIONS, machine_info
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.io import write_json_atomic
from planner.model.paper import example1

UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])
PANDA_MOTION = ([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8], [0.6, -0.2, 0.3, -1.6, 0.2, 1.9, 0.4])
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
    return [Problem(robot, q0, qf, tf=2.0) for q0, qf in random_moves(robot, count, seed)]


def timed_runs(problem: Problem, method: str, repeats: int) -> tuple[list[float], object]:
    """Wall times [s] of ``repeats`` solves with ``method``, and the last Result (None if none ran)."""
    times, res = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        res = solve(problem, method=method)
        times.append(time.perf_counter() - start)
    return times, res


def measure(problem: Problem, method: str, repeats: int, earlier: list[float] = ()) -> dict:
    """The row of ``method``: ``repeats`` runs in all, counting the ``earlier`` times; their median."""
    times, res = timed_runs(problem, method, repeats - len(earlier))
    times = [*earlier, *times]
    return {"method": method, "cost": res.cost, "status": str(res.status), "iterations": res.nit,
            "evaluations": res.nfev, "time_s": statistics.median(times), "runs": repeats}  # fmt: skip


def casadi_ipopt(problem: Problem, repeats: int) -> dict:
    """CasADi + IPOPT Hermite-Simpson collocation from the cubic: median solver call (build excluded)."""
    from benchmarks.common.evaluate import Case
    from benchmarks.peers.casadi_collocation import Collocation
    from planner.model.basis import Trajectory

    case = Case.from_problem("example1", problem)
    col = Collocation(case)
    x0 = col.guess(Trajectory.cubic(case.t0, case.tf, case.q0, case.qf, case.qd0, case.qdf, 0))
    col.solve(x0)  # warm-up (first call allocates)
    results = [col.solve(x0) for _ in range(repeats)]
    res = results[-1]
    return {"method": "casadi-ipopt", "cost": res.objective, "status": res.status,
            "iterations": res.iterations, "evaluations": None,
            "time_s": statistics.median(r.solve_time_s for r in results), "runs": repeats,
            "build_s": col.build_time_s}  # fmt: skip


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
        # sqp's runs are split around the others' (one before, the rest after), so a slow
        # stretch of a shared machine is less likely to fall on one side of the ratio only.
        before = {"sqp": timed_runs(problem, "sqp", args.repeats // 2)[0]} if args.repeats > 1 else {}
        for method in methods:
            repeats = args.repeats if method == "sqp" else 1
            row = {"case": name, **measure(problem, method, repeats, before.get(method, []))}
            reference = reference or row
            row["speedup_vs_" + reference["method"]] = reference["time_s"] / row["time_s"]
            row["cost_ratio"] = row["cost"] / reference["cost"]
            rows.append(row)
            print_row(row, reference)
        if name.startswith("example1"):
            sqp = rows[-1]
            peer = {"case": name, **casadi_ipopt(problem, args.repeats)}
            peer["speedup_vs_" + reference["method"]] = reference["time_s"] / peer["time_s"]
            peer["cost_ratio"] = peer["cost"] / reference["cost"]
            rows.append(peer)
            print_row(peer, reference)
            print(f"{'':<26} sqp vs CasADi+IPOPT solver call: {peer['time_s'] / sqp['time_s']:.2f}x faster; "
                  f"vs nelder-mead: {reference['time_s'] / sqp['time_s']:.0f}x")  # fmt: skip
    exponents = {}
    for method in ("slsqp", "sqp"):
        pts = [(int(r["case"].split()[1]), r["time_s"]) for r in rows
               if r["case"].startswith("chain") and r["method"] == method]  # fmt: skip
        if len(pts) >= 2:
            n, t = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
            exponents[method] = float(np.polyfit(n, t, 1)[0])
    print("fitted time exponent over the chains (time ~ n^p): "
          + ", ".join(f"{m} p = {e:.2f}" for m, e in exponents.items()))  # fmt: skip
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
    machine = machine_info((*VERSIONS, "casadi"))
    write_json_atomic(
        {"machine": machine, "rows": rows, "chain_time_exponent": exponents, "random_pairs": pairs}, args.out
    )
    print(f"\nwrote {args.out}")


def print_row(row: dict, reference: dict) -> None:
    ratio = reference["time_s"] / row["time_s"]
    print(
        f"{row['case']:<26} {row['method']:<12} {row['cost']:>12.5f} {row['status']:<20} "
        f"{row['iterations']:>4} {row['time_s'] * 1e3:>8.1f}ms {ratio:>7.1f}x"
    )


if __name__ == "__main__":
    main()
