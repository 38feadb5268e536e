"""terms="auto", multi-start and batch planning: measured on this machine, written to results/.

    python benchmarks/bench_terms_starts.py [--ur5] [--quick]

1. Example 1 (unconstrained) with terms="auto" at 101 and 201 samples: J per K, the
   K chosen, time; against the true optimum 96.90 and, if casadi is installed, a
   minimal Hermite-Simpson collocation solved by IPOPT in the same run.
2. Multi-start on a 3-link arm in a vertical plane (gravity) where the cubic start
   ends in a worse local optimum: 16 starts in this process vs on 2 worker processes,
   against 16 x the time of one start.
3. Batch: the same problems on local worker processes and on a Dask LocalCluster
   (2 worker processes): wall time and the overhead per problem.
4. ``--ur5``: the README's ur5 move with terms="auto" (minutes).

Writes benchmarks/results/terms_starts.json (with machine info).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robots  # noqa: E402
from planner import Problem, solve  # noqa: E402
from planner.model.paper import example1  # noqa: E402
from robots.three_link import three_link_urdf  # noqa: E402

TRUE_OPTIMUM = 96.90
ARM_Q0_DEG, ARM_QF_DEG = (-45.0, -180.0, 90.0), (0.0, 135.0, 0.0)
UR5_Q0 = (0.0, -1.2, 1.0, -1.4, -1.5, 0.0)
UR5_QF = (0.6, -1.0, 0.8, -1.2, -1.3, 0.3)
UR5_COLLOCATION = 711.31  # CasADi + IPOPT collocation started from our K = 2 plan (issue 11)


def machine() -> dict:
    """What the numbers were measured on."""
    import pinocchio
    import scipy

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "load_average": os.getloadavg(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def auto_terms(samples: int) -> dict:
    """Example 1 with terms="auto": the table and the gap to the true optimum."""
    res = solve(example1("unconstrained", samples=samples), terms="auto")
    return {
        "samples": samples,
        "status": str(res.status),
        "cost": res.cost,
        "terms": res.trajectory.fourier_terms,
        "gap_to_96_90": res.cost / TRUE_OPTIMUM - 1.0,
        "time_s": res.solve_time_s,
        "cost_by_terms": [r.to_dict() for r in res.cost_by_terms],
    }


def two_link_torques(ca, q, qd, u):
    """Inverse dynamics of the paper's two-link arm (no gravity in its plane), CasADi expressions."""
    m, inertia, l1, d = 1.0, 0.1, 1.0, 0.5
    c2, s2 = ca.cos(q[1]), ca.sin(q[1])
    m11 = 2 * inertia + m * d**2 + m * (l1**2 + d**2 + 2 * l1 * d * c2)
    m12 = inertia + m * (d**2 + l1 * d * c2)
    m22 = inertia + m * d**2
    h = m * l1 * d * s2
    tau1 = m11 * u[0] + m12 * u[1] - h * qd[1] ** 2 - 2 * h * qd[0] * qd[1]
    tau2 = m12 * u[0] + m22 * u[1] + h * qd[0] ** 2
    return ca.vertcat(tau1, tau2)


def casadi_collocation(intervals: int = 50) -> dict | None:
    """Minimal Hermite-Simpson collocation of Example 1 (q, qd, qdd at 2N+1 points), IPOPT."""
    try:
        import casadi as ca
    except ImportError:
        return None
    import pinocchio as pin

    robot = robots.load("two-link")
    rng = np.random.default_rng(0)
    for _ in range(5):  # the closed form above is the model's: check it against RNEA
        q, qd, u = rng.normal(size=(3, 2))
        ref = pin.rnea(robot.model, robot.model.createData(), robot.configuration(q)[0], qd, u)
        assert np.allclose(np.array(two_link_torques(ca, q, qd, u)).ravel(), ref, atol=1e-9)
    start = time.perf_counter()
    P, h = 2 * intervals + 1, 1.0 / intervals
    Q, QD, U = (ca.MX.sym(s, 2, P) for s in ("Q", "QD", "U"))
    tau = ca.hcat([two_link_torques(ca, Q[:, k], QD[:, k], U[:, k]) for k in range(P)])
    w = np.zeros(P)
    w[0:-1:2] += 1
    w[2::2] += 1
    w[1::2] += 4
    cost = ca.sum2(ca.sum1(tau**2) * ca.DM(w * h / 6).T)
    a, mid, b = slice(0, -1, 2), slice(1, None, 2), slice(2, None, 2)
    g = ca.vertcat(
        ca.vec(QD[:, mid] - (QD[:, a] + QD[:, b]) / 2 - h / 8 * (U[:, a] - U[:, b])),
        ca.vec(Q[:, mid] - (Q[:, a] + Q[:, b]) / 2 - h / 8 * (QD[:, a] - QD[:, b])),
        ca.vec(QD[:, b] - QD[:, a] - h / 6 * (U[:, a] + 4 * U[:, mid] + U[:, b])),
        ca.vec(Q[:, b] - Q[:, a] - h / 6 * (QD[:, a] + 4 * QD[:, mid] + QD[:, b])),
    )
    x = ca.vertcat(ca.vec(Q), ca.vec(QD), ca.vec(U))
    q0, qf = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])
    lo, hi = np.full((3, 2, P), -np.inf), np.full((3, 2, P), np.inf)
    for k, (first, last) in enumerate([(q0, qf), (np.zeros(2), np.zeros(2))]):
        lo[k, :, 0] = hi[k, :, 0] = first
        lo[k, :, -1] = hi[k, :, -1] = last
    solver = ca.nlpsol(
        "hs",
        "ipopt",
        {"x": x, "f": cost, "g": g},
        {"print_time": False, "ipopt": {"print_level": 0, "tol": 1e-10, "sb": "yes"}},
    )
    built = time.perf_counter() - start
    cubic = solve(example1("unconstrained"), maxiter=1)  # any guess: IPOPT from the cubic-like plan
    t = np.linspace(0.0, 1.0, P)
    guess = np.concatenate([cubic.trajectory(t, k).T.reshape(-1, order="F") for k in range(3)])
    start = time.perf_counter()
    sol = solver(
        x0=guess, lbx=lo.transpose(0, 2, 1).reshape(-1), ubx=hi.transpose(0, 2, 1).reshape(-1), lbg=0, ubg=0
    )
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    return {
        "points": P,
        "status": stats["return_status"],
        "cost": float(sol["f"]),
        "build_time_s": built,
        "solve_time_s": elapsed,
        "iterations": int(stats["iter_count"]),
    }


def arm_problem(directory: Path) -> Problem:
    path = directory / "three_link.urdf"
    path.write_text(three_link_urdf())
    robot = robots.load(str(path))
    # The tests' case (K = 2, 101 samples) at K = 3 on 201 samples: about 1 s a start, so the
    # pool's start-up (forking 2 workers, loading the URDF there) is not most of what is timed.
    return Problem(robot, np.deg2rad(ARM_Q0_DEG), np.deg2rad(ARM_QF_DEG), tf=1.5, terms=3, samples=201)


def multistart(problem: Problem, starts: int) -> dict:
    """One start (median of 3) vs ``starts`` in this process vs on 2 worker processes."""
    single = []
    for _ in range(3):
        clock = time.perf_counter()
        cubic = solve(problem)
        single.append(time.perf_counter() - clock)
    one = float(np.median(single))
    runs = {}
    for label, workers in (("serial", 1), ("workers_2_first", 2), ("workers_2", 2)):
        clock = time.perf_counter()
        res = solve(problem, starts=starts, seed=0, workers=workers)
        runs[label] = {
            "wall_s": time.perf_counter() - clock,
            "cost": res.cost,
            "costs": [s.cost for s in res.starts],
        }
    same = runs["serial"]["costs"] == runs["workers_2"]["costs"] == runs["workers_2_first"]["costs"]
    return {
        "starts": starts,
        "cubic_cost": cubic.cost,
        "best_cost": runs["workers_2"]["cost"],
        "single_start_s": one,
        "serial_s": runs["serial"]["wall_s"],
        "workers_2_first_s": runs["workers_2_first"]["wall_s"],
        "workers_2_s": runs["workers_2"]["wall_s"],
        "ratio_to_n_single": runs["workers_2"]["wall_s"] / (starts * one),
        "ratio_first_to_n_single": runs["workers_2_first"]["wall_s"] / (starts * one),
        "ratio_to_serial": runs["workers_2"]["wall_s"] / runs["serial"]["wall_s"],
        "same_for_1_and_2_workers": same,
        "distinct_costs": sorted({round(c, 2) for c in runs["serial"]["costs"]}),
    }


def batch_overhead(count: int) -> dict:
    """``count`` Example 1 variants on 2 local worker processes vs a 2-process Dask LocalCluster."""
    import planner

    robot = robots.load("two-link")
    docs = [
        Problem(robot, np.deg2rad([0, 30]), np.deg2rad([120 - 5 * i, 60]), tf=1.0).to_dict()
        for i in range(count)
    ]
    clock = time.perf_counter()
    local = planner.batch(docs, workers=2)
    local_wall = time.perf_counter() - clock
    out = {"problems": count, "local_wall_s": local_wall, "sum_solve_s": sum(i.solve_time_s for i in local)}
    out["local_overhead_per_problem_s"] = (2 * local_wall - out["sum_solve_s"]) / count
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        return out
    clock = time.perf_counter()
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        out["cluster_start_s"] = time.perf_counter() - clock
        planner.batch(docs[:2], client=client)  # workers import planner once
        clock = time.perf_counter()
        remote = planner.batch(docs, client=client)
        out["dask_wall_s"] = time.perf_counter() - clock
    out["dask_sum_solve_s"] = sum(i.solve_time_s for i in remote)
    out["dask_overhead_per_problem_s"] = (2 * out["dask_wall_s"] - out["dask_sum_solve_s"]) / count
    out["identical_costs"] = [i.cost for i in remote] == [i.cost for i in local]
    return out


def ur5_auto() -> dict:
    """The README's ur5 move (tf = 2 s, URDF limits): K = 2 against terms="auto"."""
    robot = robots.load("ur5")
    res = solve(Problem(robot, UR5_Q0, UR5_QF, tf=2.0), terms="auto")
    k2 = next(r.cost for r in res.cost_by_terms if r.terms == 2)
    return {
        "status": str(res.status),
        "cost": res.cost,
        "terms": res.trajectory.fourier_terms,
        "time_s": res.solve_time_s,
        "gap_closed": (k2 - res.cost) / (k2 - UR5_COLLOCATION),
        "message": res.message,
        "cost_by_terms": [r.to_dict() for r in res.cost_by_terms],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ur5", action="store_true", help="also the ur5 move (minutes)")
    parser.add_argument("--quick", action="store_true", help="8 starts and 4 batch problems")
    args = parser.parse_args()
    report: dict = {"machine": machine()}
    print("1. Example 1, terms=auto (true optimum 96.90)")
    print("   samples   K      J    gap [%]  time [s]  J per K")
    for samples in (101, 201):
        r = auto_terms(samples)
        report[f"example1_auto_{samples}"] = r
        table = ", ".join(f"{row['cost']:.4f}" for row in r["cost_by_terms"])
        print(
            f"   {samples:7d}  {r['terms']:2d}  {r['cost']:.4f}  {100 * r['gap_to_96_90']:7.3f}  "
            f"{r['time_s']:8.2f}  {table}"
        )
    col = casadi_collocation()
    report["example1_casadi_collocation"] = col
    if col:
        print(
            f"   CasADi+IPOPT Hermite-Simpson, {col['points']} points: J {col['cost']:.4f} "
            f"({col['status']}), "
            f"build {col['build_time_s']:.2f} s + solve {col['solve_time_s']:.2f} s"
        )
    starts = 8 if args.quick else 16
    with tempfile.TemporaryDirectory() as tmp:
        m = multistart(arm_problem(Path(tmp)), starts)
    report["multistart"] = m
    print(
        f"2. Multi-start, 3-link vertical arm: cubic start J {m['cubic_cost']:.2f}, best of {starts} "
        f"{m['best_cost']:.2f}; local optima {m['distinct_costs']}"
    )
    print(
        f"   one start {m['single_start_s']:.3f} s; {starts} starts: in-process {m['serial_s']:.2f} s, "
        f"2 workers {m['workers_2_s']:.2f} s (first pool {m['workers_2_first_s']:.2f} s)"
    )
    print(
        f"   2 workers / ({starts} x one start) = {m['ratio_to_n_single']:.2f} (first pool "
        f"{m['ratio_first_to_n_single']:.2f}); / in-process = {m['ratio_to_serial']:.2f}; "
        f"same plan with 1 and 2 workers: {m['same_for_1_and_2_workers']}"
    )
    b = batch_overhead(4 if args.quick else 12)
    report["batch"] = b
    print(
        f"3. Batch of {b['problems']}: local 2 workers {b['local_wall_s']:.2f} s "
        f"(overhead {b['local_overhead_per_problem_s']:.3f} s/problem)",
        end="",
    )
    if "dask_wall_s" in b:
        print(
            f"; Dask LocalCluster (start {b['cluster_start_s']:.1f} s) {b['dask_wall_s']:.2f} s "
            f"(overhead {b['dask_overhead_per_problem_s']:.3f} s/problem), same costs: {b['identical_costs']}"
        )
    else:
        print("; Dask not installed")
    if args.ur5:
        u = ur5_auto()
        report["ur5_auto"] = u
        rows = ", ".join(f"K{r['terms']} {r['cost']:.2f} {r['status']}" for r in u["cost_by_terms"])
        print(
            f"4. ur5 terms=auto: J {u['cost']:.2f} at K {u['terms']} ({u['status']}), {u['time_s']:.0f} s; "
            f"gap K=2 -> collocation closed {100 * u['gap_closed']:.0f} %; {rows}"
        )
    out = ROOT / "benchmarks" / "results" / "terms_starts.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
