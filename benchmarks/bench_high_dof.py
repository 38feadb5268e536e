"""The default solver on whole-body robots: many joints, URDF limits, thousands of limit rows.

Run: OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_high_dof [--moves 3]

For talos (30 joints) and romeo (31), with the base welded to the world (``fixed_base``):
``--moves`` seeded start/goal pairs (benchmarks/common/moves.py, seed 1), tf 2 s, default
settings (URDF position, velocity and effort limits), a 120 s time limit. Prints one row
per move (status, iterations, cost, constraint points after certification, time) and
writes benchmarks/results/high_dof.json with the machine. Each point the certification
adds carries a row per limit column: talos ends with about 1,500 points, 2 x 90,300
position and velocity rows over 180 variables (planner/solvers/row_blocks.py keeps them
per joint).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import robots
from benchmarks.common.machine import machine_info
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.io import write_json_atomic

RESULTS = Path(__file__).resolve().parent / "results" / "high_dof.json"
ROBOTS = ("talos", "romeo")
SEED, TF_S, TIME_LIMIT_S = 1, 2.0, 120.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    rows = []
    print(f"{'robot':<8}{'joints':>7}{'move':>5}  {'status':<15}{'nit':>5}{'cost':>12}", end="")
    print(f"{'points':>8}{'time':>9}")
    for name in ROBOTS:
        robot = robots.load(name)
        for move, (q0, qf) in enumerate(random_moves(robot, args.moves, SEED)):
            problem = Problem(robot, q0, qf, tf=TF_S, fixed_base=True)
            clock = time.perf_counter()
            res = solve(problem, time_limit=TIME_LIMIT_S)
            row = {
                "robot": name, "joints": robot.n, "move": move, "status": str(res.status),
                "iterations": res.nit, "cost": res.cost, "time_s": time.perf_counter() - clock,
                "constraint_points": len(res.extra.get("constraint_points", ())), "message": res.message,
            }  # fmt: skip
            rows.append(row)
            print(
                f"{name:<8}{robot.n:>7}{move:>5}  {row['status']:<15}{res.nit:>5}{res.cost:>12.3f}"
                f"{row['constraint_points']:>8}{row['time_s']:>8.1f}s",
                flush=True,
            )
    machine = machine_info()
    write_json_atomic({"machine": machine, "seed": SEED, "rows": rows}, args.out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
