"""Constrained plans on real robots: limits, obstacles, end-effector goals, via points.

Run from the repository root: python -m benchmarks.bench_constraints [--repeats 3]
Prints a table (robot, constraint kinds, cost, tf, worst margin per kind, solve time)
and writes benchmarks/results/constraints.json. Every margin is the worst over the
dense check grid (10x the samples) in the constraint's unit: [N m], [rad/s], [m] ...;
goal and via rows show minus the error. Times are the median of ``--repeats`` runs.

BLAS threads: on a small shared machine set OPENBLAS_NUM_THREADS=1; SLSQP's many
small matrix products are several times slower with contending BLAS threads.
"""

from __future__ import annotations

import argparse
import platform
import re
import statistics
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

import robots
from planner import Problem, solve
from planner.io import write_json_atomic
from planner.model.obstacles import Box, Capsule, Sphere
from planner.model.targets import FrameTarget, ViaPoint

SAMPLES, TERMS = 31, 2
UR5_Q0 = [-0.6, -1.2, 1.4, -1.8, -1.57, 0.0]
UR5_QF = [0.6, -1.0, 1.2, -1.6, -1.4, 0.3]
UR5_PAN_QF = [0.6, -1.2, 1.4, -1.8, -1.57, 0.0]
ELBOW_SPHERE = Sphere([0.011, 0.012, 0.514], 0.06)  # on the elbow's unconstrained path (tests too)


def _placement(robot, q, frame: str) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(np.asarray(q, dtype=float))[0])
    return data.oMf[robot.model.getFrameId(frame)].copy()


def _peaks(result, order: int) -> np.ndarray:
    """Largest |order-th derivative| per joint over 301 instants of the closed form."""
    tr = result.trajectory
    return np.abs(tr(np.linspace(tr.t0, tr.tf, 301), order)).max(axis=0)


def _limited(name: str, q0, qf, field: str, order: int | None, **kw) -> Problem:
    """80 % of the unconstrained plan's peaks as limits on the joints that move hard."""
    robot = robots.load(name)
    base = {"tf": 1.0, "terms": TERMS, "samples": SAMPLES, **kw}
    off = {field: False} if field in ("torque_limits", "velocity_limits") else {}
    free = solve(Problem(robot, q0, qf, **off, **base))
    peak = np.abs(free.tau).max(axis=0) if order is None else _peaks(free, order)
    limit = np.where(peak > 0.25 * peak.max(), 0.8 * peak, np.inf)
    return Problem(robot, q0, qf, **{field: limit}, **base)


def _fallback_two_link(directory: Path) -> Problem:
    """The two-link arm without collision geometry (fallback capsules), a ball where its tip passes."""
    text = re.sub(r"<collision>.*?</collision>", "", robots.two_link_urdf(), flags=re.S)
    path = directory / "two_link_no_collision.urdf"
    path.write_text(text)
    robot = robots.load(str(path))
    q0, qf = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])
    q = solve(Problem(robot, q0, qf, samples=SAMPLES)).trajectory(0.2)[0]
    tip = np.array([np.cos(q[0]) + np.cos(q.sum()), np.sin(q[0]) + np.sin(q.sum()), 0.0])
    return Problem(robot, q0, qf, samples=SAMPLES, obstacles=[Sphere(tip, 0.1)])


TWO_LINK = (np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0]))
KINOVA = ([0.0, 2.9, 1.3, -2.0, 1.4, 0.0], [0.5, 3.1, 1.6, -1.5, 1.7, 0.5])
PANDA = ([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8], [0.5, -0.2, 0.2, -1.6, 0.2, 1.8, 0.5])
Z1 = ([0.0, 1.0, -1.0, 0.0, 0.0, 0.0], [0.8, 1.5, -1.6, 0.4, 0.3, 0.5])
UR5_BASE = {"tf": 1.5, "terms": TERMS, "samples": SAMPLES, "accel_weight": 1e-3}


def _ur5_obstacles() -> Problem:
    box = Box([0.011, 0.012, 0.514], [0.08, 0.06, 0.1], [0.3, -0.2, 0.5])
    capsule = Capsule([0.4, -0.4, 0.0], [0.4, -0.4, 0.3], 0.03)
    pairs = [("wrist_3_link", "upper_arm_link"), ("wrist_2_link", "shoulder_link")]
    return Problem(
        robots.load("ur5"), UR5_Q0, UR5_PAN_QF, obstacles=[box, capsule], self_collision=pairs, **UR5_BASE
    )


def _ur5_goal(pose: bool, obstacles: tuple = ()) -> Problem:
    ur5 = robots.load("ur5")
    target = _placement(ur5, [0.4, -1.0, 1.2, -1.6, -1.4, 0.3], "tool0")
    goal = FrameTarget.from_se3("tool0", target) if pose else FrameTarget("tool0", target.translation)
    return Problem(ur5, UR5_Q0, goal=goal, obstacles=list(obstacles), **UR5_BASE)


def _panda_goal() -> Problem:
    panda = robots.load("panda")
    goal = FrameTarget.from_se3("panda_hand_tcp", _placement(panda, PANDA[1], "panda_hand_tcp"))
    kw = {"tf": 1.5, "terms": TERMS, "samples": SAMPLES, "accel_weight": 1.0}
    return Problem(panda, PANDA[0], goal=goal, posture=PANDA[1], posture_weight=10.0, **kw)


def _ur5_vias() -> Problem:
    ur5 = robots.load("ur5")
    via_p = _placement(ur5, [0.2, -1.05, 1.25, -1.65, -1.45, 0.2], "tool0").translation
    vias = [
        ViaPoint(0.5, q=[0.0, -1.1, 1.3, -1.7, -1.5, 0.1]),
        ViaPoint(1.0, target=FrameTarget("tool0", via_p)),
    ]
    return Problem(ur5, UR5_Q0, [0.4, -1.0, 1.2, -1.6, -1.4, 0.3], via_points=vias, **UR5_BASE)


def _ur5_pan_infeasible() -> Problem:
    # 1 rad in 0.5 s needs >= 4 I D / T^2 = 70 N m (I = 4.38 kg m^2): 35 N m cannot do it.
    robot = robots.load("ur5", joints=["shoulder_pan_joint"])
    return Problem(robot, [0.0], [1.0], tf=0.5, samples=SAMPLES, torque_limits=35.0, velocity_limits=False)


def cases(directory: Path) -> dict[str, Callable[[], Problem]]:
    """Problem builders by name; the two-link cases are the paper's Example 1 motion."""
    return {
        "two-link Example 1, no limits": lambda: Problem(robots.load("two-link"), *TWO_LINK, tf=1.0),
        "two-link |tau| <= 80% of free peak": lambda: _limited("two-link", *TWO_LINK, "torque_limits", None),
        "ur5 torque (80% of free peaks)": lambda: _limited(
            "ur5", UR5_Q0, UR5_QF, "torque_limits", None, accel_weight=1e-3
        ),
        "kinova URDF velocity limits": lambda: Problem(
            robots.load("kinova"), *KINOVA, tf=1.0, terms=TERMS, samples=SAMPLES, accel_weight=0.1
        ),
        "panda acceleration (80%)": lambda: _limited("panda", *PANDA, "accel_limits", 2, accel_weight=1.0),
        "z1 jerk (80%)": lambda: _limited("z1", *Z1, "jerk_limits", 3, accel_weight=0.1),
        "ur5 sphere on the elbow path": lambda: Problem(
            robots.load("ur5"), UR5_Q0, UR5_PAN_QF, obstacles=[ELBOW_SPHERE], **UR5_BASE
        ),
        "ur5 box + capsule + self-collision": _ur5_obstacles,
        "two-link fallback capsules, sphere": lambda: _fallback_two_link(directory),
        "ur5 tool0 position goal": lambda: _ur5_goal(pose=False),
        "ur5 tool0 pose goal + sphere": lambda: _ur5_goal(pose=True, obstacles=(ELBOW_SPHERE,)),
        "panda hand pose goal + posture": _panda_goal,
        "ur5 joint + tool0 via points": _ur5_vias,
        "ur5 pan, infeasible torque limit": _ur5_pan_infeasible,
    }


def measure(build: Callable[[], Problem], repeats: int) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fallback case warns on purpose
        problem = build()
        times, res = [], None
        for _ in range(repeats):
            start = time.perf_counter()
            res = solve(problem)
            times.append(time.perf_counter() - start)
    return {
        "robot": problem.robot.name,
        "joints": problem.robot.n,
        "kinds": list(res.margins),
        "cost": res.cost,
        "cost_terms": res.cost_terms,
        "tf": res.tf,
        "samples": problem.samples,
        "margins": res.margins,
        "status": res.status,
        "message": res.message,
        "iterations": res.nit,
        "evaluations": res.nfev,
        "constraint_points_added": res.extra.get("constraint_points_added", 0),
        "time_s": statistics.median(times),
        "runs": repeats,
    }


UNITS = {
    "position_limits": "rad", "state_box": "rad", "velocity_limits": "rad/s", "acceleration_limits": "rad/s2",
    "jerk_limits": "rad/s3", "torque_limits": "Nm", "obstacles": "m", "self_collision": "m",
    "goal_position": "m", "goal_orientation": "rad", "via_joints": "rad", "via_position": "m",
}  # fmt: skip


def print_row(name: str, row: dict) -> None:
    margins = ", ".join(f"{k} {v:.3g} {UNITS.get(k, '')}".rstrip() for k, v in row["margins"].items())
    print(
        f"{name:<36} {row['robot']:<16} cost {row['cost']:>10.4g}  tf {row['tf']:.2f}  "
        f"{row['time_s'] * 1e3:>7.0f} ms  {row['status']:<12} | {margins or '-'}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "constraints.json"))
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, build in cases(Path(tmp)).items():
            row = {"problem": name, **measure(build, args.repeats)}
            rows.append(row)
            print_row(name, row)
    write_json_atomic(
        {"machine": platform.platform(), "python": platform.python_version(), "rows": rows}, args.out
    )
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
