"""Minimum time vs the number K of Fourier terms, against the exact bang-bang time.

Run: python benchmarks/bench_min_time.py [--max-terms 12] [--samples 101] [--methods sqp,slsqp]
Prints the table of docs/problem-files.md ("time" cost) and writes
benchmarks/results/min_time.json with the machine it ran on.

The case has a closed-form answer: the two-link arm's joint 1 alone (joint 2 locked at
0, so the inertia I about joint 1 is constant and the arm moves in a horizontal plane:
no gravity torque), |tau| <= L = 10 N m, 90 deg from rest to rest. The minimum time is
bang-bang, full torque for half the way and full braking for the other half:
T* = 2 sqrt(theta I / L). The planner minimises J = tf (costs = {effort = 0, time = 1})
over a free final time in [0.1, 5] s from a 3 s initial guess; a smooth Fourier series
approaches the bang-bang torque only slowly (like a square wave), which the table
measures, for each method (the default sqp, and slsqp). A row whose status is not
"success" is a solve that did not converge (SLSQP then returns its last feasible point,
typically the 3 s start). The samples are at least the K rule's 8 (K + 1) + 1.

BLAS threads: on a small shared machine set OPENBLAS_NUM_THREADS=1.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy

import robots
from planner import Problem, solve
from planner.io import write_json_atomic
from planner.model.resolution import min_samples

RESULTS = Path(__file__).resolve().parent / "results" / "min_time.json"
TORQUE_LIMIT = 10.0  # [N m]
THETA = np.pi / 2  # [rad], 90 deg
TF_GUESS, TF_RANGE = 3.0, (0.1, 5.0)  # [s]
HEADER = "method    K  samples    tf [s]   above T*    torque margin    nit  time [s]  status"


def exact_time(robot) -> tuple[float, float, float]:
    """(I [kg m^2], largest gravity torque [N m], T* [s]) of the single-joint case."""
    model, data = robot.model, robot.model.createData()
    inertia = float(pin.crba(model, data, robot.configuration(np.zeros((1, 1)))[0])[0, 0])
    angles = np.linspace(0.0, THETA, 7)[:, None]
    zeros = np.zeros_like(angles)
    gravity = float(np.abs(robot.inverse_dynamics(angles, zeros, zeros)).max())
    return inertia, gravity, 2.0 * np.sqrt(THETA * inertia / TORQUE_LIMIT)


def machine() -> dict:
    """Where the numbers were measured: they are wall-clock times on a possibly shared machine."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pin.__version__,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def run(robot, method: str, terms: int, samples: int, t_star: float) -> dict:
    samples = max(samples, min_samples(terms))
    problem = Problem(
        robot, [0.0], [THETA], tf=TF_GUESS, tf_range=TF_RANGE, terms=terms, samples=samples,
        torque_limits=TORQUE_LIMIT, costs={"effort": 0.0, "time": 1.0},
    )  # fmt: skip
    start = time.perf_counter()
    res = solve(problem, method=method)
    elapsed = time.perf_counter() - start
    return {
        "method": method,
        "terms": terms,
        "samples": samples,
        "tf": res.tf,
        "above_exact": res.tf / t_star - 1.0,
        "status": str(res.status),
        "torque_margin": res.margins.get("torque_limits"),
        "peak_torque": float(np.abs(res.tau).max()),
        "iterations": res.nit,
        "evaluations": res.nfev,
        "time_s": elapsed,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-terms", type=int, default=12, metavar="K", help="K = 0..this (default 12)")
    parser.add_argument("--samples", type=int, default=101, help="odd number of samples (default 101)")
    parser.add_argument("--methods", default="sqp,slsqp", help="comma-separated solvers (default sqp,slsqp)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    robot = robots.load("two-link", joints=["joint1"])
    inertia, gravity, t_star = exact_time(robot)
    print(
        f"two-link joint 1 (joint 2 locked): I = {inertia:.4f} kg m^2, "
        f"max |gravity torque| {gravity:.2g} N m, |tau| <= {TORQUE_LIMIT:g} N m, "
        f"90 deg rest to rest: T* = {t_star:.4f} s; {args.samples} samples"
    )
    print(HEADER)
    rows = []
    for method, terms in ((m, k) for m in args.methods.split(",") for k in range(args.max_terms + 1)):
        row = run(robot, method, terms, args.samples, t_star)
        rows.append(row)
        print(
            f"{method:<7} {terms:>3}  {row['samples']:>7}  {row['tf']:>8.4f}  "
            f"{100 * row['above_exact']:>8.2f}%  "
            f"{row['torque_margin']:>11.2e} N m  {row['iterations']:>5}  {row['time_s']:>8.2f}  "
            f"{row['status']}",
            flush=True,
        )
    document = {
        "case": {
            "robot": "two-link",
            "joints": ["joint1"],
            "inertia_kg_m2": inertia,
            "max_gravity_torque_N_m": gravity,
            "torque_limit_N_m": TORQUE_LIMIT,
            "theta_rad": THETA,
            "tf_guess_s": TF_GUESS,
            "tf_range_s": list(TF_RANGE),
            "samples": args.samples,
            "costs": {"effort": 0.0, "time": 1.0},
            "exact_min_time_s": t_star,
        },
        "machine": machine(),
        "rows": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(document, args.out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
