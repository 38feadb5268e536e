"""Torque limits near the plan's peaks: the staged solve (kinematic_first) against the direct one.

Run: OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_torque_limits [--pairs 6] [--robots ur5,panda,z1]

For each robot, seeded start/goal pairs as in bench_solver (q0 inside the joint limits
less 10 % of their span, qf = q0 + a uniform step of at most 1 rad, tf 2 s): the plan
without torque limits, then every joint limited to 95 % and to 80 % of that plan's peak
|tau| (on 801 instants, at least 0.5 N m), solved by the default sqp twice in this
process: staged (the default: planner.solvers.kinematic_first) and direct (the torque
rows in from the cubic guess, as before the stages). Prints one row per case and the
totals; writes benchmarks/results/torque_limits.json with the machine.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import robots
from benchmarks.common.machine import machine_info
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.dynamics.inverse import inverse_dynamics
from planner.io import write_json_atomic
from planner.solvers import kinematic_first

RESULTS = Path(__file__).resolve().parent / "results" / "torque_limits.json"
FRACTIONS = (0.95, 0.8)


def peak_torques(robot: robots.Robot, res, instants: int = 801) -> np.ndarray:
    """max |tau| [N m] per joint of a plan on ``instants`` evenly spaced instants."""
    tr = res.trajectory
    t = np.linspace(tr.t0, tr.tf, instants)
    tau = inverse_dynamics(robot, robot.model.createData(), tr(t), tr(t, 1), tr(t, 2))
    return np.abs(tau).max(axis=0)


def timed(problem: Problem, staged: bool) -> dict:
    kept = kinematic_first.METHODS
    kinematic_first.METHODS = kept if staged else frozenset()
    try:
        clock = time.perf_counter()
        res = solve(problem)
        elapsed = time.perf_counter() - clock
    finally:
        kinematic_first.METHODS = kept
    return {"cost": res.cost, "status": str(res.status), "iterations": res.nit, "time_s": elapsed}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=6)
    parser.add_argument("--robots", default="ur5,panda,z1")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    rows = []
    print(f"{'robot':<6} {'pair':>4} {'frac':>5} {'unlimited':>10} | {'direct':>22} | {'staged':>22}")
    for name in args.robots.split(","):
        robot = robots.load(name)
        for k, (q0, qf) in enumerate(random_moves(robot, args.pairs, seed=7)):
            free = solve(Problem(robot, q0, qf, tf=2.0, torque_limits=False))
            peak = peak_torques(robot, free)
            for frac in FRACTIONS:
                problem = Problem(robot, q0, qf, tf=2.0, torque_limits=np.maximum(frac * peak, 0.5))
                row = {"robot": name, "pair": k, "fraction": frac, "unlimited_cost": free.cost}
                row["direct"], row["staged"] = timed(problem, False), timed(problem, True)
                rows.append(row)
                cells = [f"{r['cost']:9.2f} {r['status'][:10]:<10} {r['time_s']:4.1f}s" for r in
                         (row["direct"], row["staged"])]  # fmt: skip
                print(f"{name:<6} {k:>4} {frac:>5.2f} {free.cost:>10.2f} | {cells[0]} | {cells[1]}")
    summary = {}
    for key in ("direct", "staged"):
        summary[key] = {
            "success": sum(r[key]["status"] == "success" for r in rows),
            "time_s": sum(r[key]["time_s"] for r in rows),
        }
    both = [r for r in rows if r["direct"]["status"] == r["staged"]["status"] == "success"]
    summary["cases"] = len(rows)
    summary["staged_cheaper_by_0.1pct"] = sum(r["staged"]["cost"] < 0.999 * r["direct"]["cost"] for r in both)
    summary["staged_dearer_by_0.1pct"] = sum(r["staged"]["cost"] > 1.001 * r["direct"]["cost"] for r in both)
    d, s = summary["direct"], summary["staged"]
    print(
        f"{len(rows)} cases: success direct {d['success']}, staged {s['success']}; where both succeed, "
        f"staged cheaper (by > 0.1 %) in {summary['staged_cheaper_by_0.1pct']}, dearer in "
        f"{summary['staged_dearer_by_0.1pct']}; total time direct {d['time_s']:.1f} s, "
        f"staged {s['time_s']:.1f} s"
    )
    machine = machine_info()
    write_json_atomic({"machine": machine, "rows": rows, "summary": summary}, args.out)


if __name__ == "__main__":
    main()
