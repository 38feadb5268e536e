"""Reliability sweep: seeded moves on real arms under the settings a user reaches for, default solver.

Run: OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_reliability [--moves 4] [--workers 2]

For each robot, ``--moves`` seeded start/goal pairs (benchmarks/common/moves.py, seed 11:
q0 inside the joint limits less 10 % of their span, qf = q0 + a uniform step of at most
1 rad per joint; tf 2 s), each planned with the URDF limits (position, velocity, effort)
and one of: nothing more ("default"); the state box; a free final time in [0.5, 4] s at
50 cost units per second; acceleration limits of 3 rad/s^2 and jerk limits of 30 rad/s^3;
K = 5 terms; an end-effector position goal (the last body frame's position at qf), a pose
goal with qf as posture; a via point (that frame's position at (q0 + qf) / 2 at t = 1 s).
Every solve has a 60 s time limit. Prints the successes per robot and setting, then every
case that did not succeed with its message, and writes benchmarks/results/reliability.json.
A status other than "success" is not necessarily wrong: some combinations have no
solution of this form (the message says which constraints cannot be met together).
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pinocchio as pin

import robots
from benchmarks.common.machine import machine_info
from benchmarks.common.moves import random_moves
from planner import Problem, solve
from planner.dynamics.kinematics import frame_id, frame_pose
from planner.io import write_json_atomic
from planner.model.targets import FrameTarget, ViaPoint

RESULTS = Path(__file__).resolve().parent / "results" / "reliability.json"
ROBOTS = ("ur3", "ur5", "ur10", "panda", "kinova", "z1", "xarm7", "talos_arm", "bravo7_no_ee")
SETTINGS = ("default", "state_box", "free_time", "accel_jerk", "terms_5", "goal_position", "goal_pose", "via")
SEED, TF_S, TIME_LIMIT_S = 11, 2.0, 60.0


def _placement(robot: robots.Robot, q: np.ndarray, frame: str) -> pin.SE3:
    return frame_pose(robot, robot.model.createData(), np.asarray(q, dtype=float), frame_id(robot, frame))


def problem(robot: robots.Robot, q0: np.ndarray, qf: np.ndarray, setting: str) -> Problem:
    """The seeded move (q0, qf) under ``setting`` (see the module docstring)."""
    frame = [f for f in robot.model.frames if f.type == pin.FrameType.BODY][-1].name
    middle = _placement(robot, 0.5 * (q0 + qf), frame).translation
    if setting == "goal_position":
        return Problem(robot, q0, tf=TF_S, goal=FrameTarget(frame, _placement(robot, qf, frame).translation))
    if setting == "goal_pose":
        goal = FrameTarget.from_se3(frame, _placement(robot, qf, frame))
        return Problem(robot, q0, tf=TF_S, goal=goal, posture=qf, posture_weight=1.0)
    extra = {
        "default": {},
        "state_box": {"state_box": True},
        "free_time": {"tf_range": (0.5, 4.0), "time_weight": 50.0},
        "accel_jerk": {"accel_limits": 3.0, "jerk_limits": 30.0},
        "terms_5": {"terms": 5},
        "via": {"via_points": [ViaPoint(1.0, target=FrameTarget(frame, middle))]},
    }[setting]
    return Problem(robot, q0, qf, tf=TF_S, **extra)


def run_robot(job: tuple[str, int]) -> list[dict]:
    """Every setting of every move of one robot (one worker process)."""
    name, moves = job
    robot = robots.load(name)
    rows = []
    for index, (q0, qf) in enumerate(random_moves(robot, moves, SEED)):
        for setting in SETTINGS:
            clock = time.perf_counter()
            res = solve(problem(robot, q0, qf, setting), time_limit=TIME_LIMIT_S)
            rows.append({"robot": name, "move": index, "setting": setting, "status": str(res.status),
                         "cost": res.cost, "iterations": res.nit, "time_s": time.perf_counter() - clock,
                         "message": "" if res.success else res.message})  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=4)
    parser.add_argument("--robots", default=",".join(ROBOTS))
    parser.add_argument("--workers", type=int, default=2, help="processes (one robot each at a time)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    jobs = [(name, args.moves) for name in args.robots.split(",")]
    clock = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [row for part in pool.map(run_robot, jobs) for row in part]
    wall = time.perf_counter() - clock
    print(f"{'robot':<14}" + "".join(f"{s:>14}" for s in SETTINGS) + f"{'median s':>10}")
    for name, _ in jobs:
        mine = [r for r in rows if r["robot"] == name]
        cells = []
        for setting in SETTINGS:
            some = [r for r in mine if r["setting"] == setting]
            cells.append(f"{sum(r['status'] == 'success' for r in some)}/{len(some)}")
        median = statistics.median(r["time_s"] for r in mine)
        print(f"{name:<14}" + "".join(f"{c:>14}" for c in cells) + f"{median:>10.2f}")
    ok = sum(r["status"] == "success" for r in rows)
    print(f"success {ok}/{len(rows)}; wall {wall:.0f} s on {args.workers} processes")
    for r in rows:
        if r["status"] != "success":
            print(f"  {r['robot']} move {r['move']} {r['setting']}: {r['status']}: {r['message'][:160]}")
    machine = machine_info()
    report = {"machine": machine, "seed": SEED, "rows": rows, "success": ok, "count": len(rows)}
    write_json_atomic(report, args.out)


if __name__ == "__main__":
    main()
