"""terms="auto", multi-start and batch planning: measured on this machine, written to results/.

    python benchmarks/bench_terms_starts.py [--quick] [--repeats R] [--wait-idle S]

1. Example 1 (unconstrained) with terms="auto" at 101 and 201 samples: J per K, the K
   chosen and the time, against the true optimum 96.90 and CasADi + IPOPT Hermite-Simpson
   collocation (benchmarks/peers/casadi_collocation.py: build + solve) in the same run.
2. The README's ur5 move (tf = 2 s, URDF limits) with terms="auto": J per K and the share
   of the gap K = 2 -> collocation closed, the collocation solved from our K = 2 plan in
   the same run (skipped with --quick).
3. Multi-start on a 3-link arm in a vertical plane (gravity), K = 3 on 201 samples, where
   the cubic start ends in a worse local optimum: 16 starts in this process, on 2
   workers (this process + 1 worker process, started for the call: the first call of a
   fresh process, where the forkserver boots, and later calls) and on a kept
   WorkerPool(2) (2 processes started once), against two "16 single-start times": 16 x the cubic
   start's time (3 solves just before and 3 just after the 2-worker runs, median), and the 16
   starts solved one after the other (their serial time). The
   machine is shared: the runs are interleaved R times (medians and minima), and the parallel
   capacity available at the time (a pure-Python loop on 1 and 2 processes) is printed.
4. Batch: the same problems on local worker processes and on a Dask LocalCluster
   (2 worker processes): wall time and the overhead per problem.
5. Batch of seeded ur5 moves (a robot whose meshes take 1 s to load): workers=1,
   workers=2 and a kept WorkerPool(2), wall times against the sum of the solve times.

Writes benchmarks/results/terms_starts.json (with machine info).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import robots  # noqa: E402
from benchmarks.common.evaluate import Case, evaluate  # noqa: E402
from benchmarks.common.machine import blas_kernels, cpu_model  # noqa: E402
from planner import Problem, WorkerPool, solve  # noqa: E402
from planner.model.basis import Trajectory  # noqa: E402
from planner.model.paper import example1  # noqa: E402
from planner.solvers import multistart as ms  # noqa: E402
from robots.three_link import three_link_urdf  # noqa: E402

TRUE_OPTIMUM = 96.90
ARM_Q0_DEG, ARM_QF_DEG = (-45.0, -180.0, 90.0), (0.0, 135.0, 0.0)
UR5_Q0 = (0.0, -1.2, 1.0, -1.4, -1.5, 0.0)
UR5_QF = (0.6, -1.0, 0.8, -1.2, -1.3, 0.3)
UR5_COLLOCATION = 711.31  # CasADi + IPOPT collocation started from our K = 2 plan (issue 11)
STARTS = 16
IDLE_CAPACITY = 1.7  # --wait-idle: a repeat starts once 2 processes get this speed-up


def machine() -> dict:
    """What the numbers were measured on."""
    import pinocchio
    import scipy

    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu": cpu_model(),
        "blas": blas_kernels(),
        "cores": os.cpu_count(),
        "load_average": os.getloadavg(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
    }


def auto_row(res) -> dict:
    """A terms="auto" Result as a JSON row, with its table of J per K."""
    return {
        "status": str(res.status),
        "cost": res.cost,
        "terms": res.trajectory.fourier_terms,
        "iterations": res.nit,
        "time_s": res.solve_time_s,
        "message": res.message,
        "cost_by_terms": [r.to_dict() for r in res.cost_by_terms],
    }


def collocation(problem: Problem, start, intervals: int = 100) -> dict | None:
    """The peer CasADi + IPOPT Hermite-Simpson collocation of ``problem`` from ``start``, judged densely."""
    try:
        from benchmarks.peers.casadi_collocation import Collocation
    except ImportError:  # casadi is optional
        return None
    case = Case.from_problem("case", problem)
    col = Collocation(case, intervals=intervals)
    res = col.solve(col.guess(start))
    ev = evaluate(case, col.trajectory(res))
    return {
        "intervals": intervals,
        "status": res.status,
        "cost": ev.cost,
        "own_cost": res.objective,
        "worst_relative_violation": ev.worst_relative,
        "iterations": res.iterations,
        "build_time_s": col.build_time_s,
        "solve_time_s": res.solve_time_s,
        "time_s": col.build_time_s + res.solve_time_s,
    }


def print_table(label: str, rows: list[dict]) -> None:
    print(f"   {label}:  K   J            status       time [s]")
    for r in rows:
        cells = f"{r['terms']:2d}  {r['cost']:11.4f}  {r['status']:12s} {r['solve_time_s']:7.2f}"
        print(f"   {'':{len(label)}}   {cells}")


def example1_section(report: dict, repeats: int) -> None:
    """terms="auto" at 101 and 201 samples against the collocation (build + solve), interleaved.

    One warm-up of each (imports, first allocations), then ``repeats`` rounds of: the
    collocation built and solved from the cubic, our search at 101 samples, at 201 samples.
    Medians, and the median of each round's ratio (the machine is shared).
    """
    print(f"1. Example 1, terms=auto (true optimum {TRUE_OPTIMUM})")
    cubic = Trajectory.cubic(
        0.0, 1.0, np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0]), np.zeros(2), np.zeros(2), 0
    )
    problems = {samples: example1("unconstrained", samples=samples) for samples in (101, 201)}
    col = collocation(example1("unconstrained"), cubic)  # warm-up
    for problem in problems.values():
        solve(problem, terms="auto")  # warm-up
    cols, ours = [], {samples: [] for samples in problems}
    rows = {}
    for _ in range(repeats):
        col = collocation(example1("unconstrained"), cubic)
        if col:
            cols.append(col)
        for samples, problem in problems.items():
            res, wall_s = timed_solve(problem, terms="auto")
            ours[samples].append(wall_s)
            rows[samples] = res
    if cols:
        col = dict(cols[-1])
        col["time_s"] = float(np.median([c["time_s"] for c in cols]))
        col["times_s"] = [c["time_s"] for c in cols]
        report["example1_casadi_collocation"] = col
    for samples, res in rows.items():
        r = auto_row(res)
        r["wall_s"] = float(np.median(ours[samples]))
        r["wall_times_s"] = ours[samples]
        r["gap_to_96_90"] = r["cost"] / TRUE_OPTIMUM - 1.0
        if cols:
            r["time_over_collocation"] = r["wall_s"] / col["time_s"]
            r["median_round_ratio"] = float(
                np.median([o / c["time_s"] for o, c in zip(ours[samples], cols, strict=True)])
            )
        report[f"example1_auto_{samples}"] = r
        print_table(f"{samples} samples", r["cost_by_terms"])
        print(
            f"   -> K = {r['terms']}, J = {r['cost']:.4f} ({100 * r['gap_to_96_90']:+.3f} % from 96.90), "
            f"{r['iterations']} iterations, {r['wall_s']:.3f} s (median of {repeats})"
            + (
                f" = {r['time_over_collocation']:.2f} x the collocation's (median round ratio "
                f"{r['median_round_ratio']:.2f})"
                if cols
                else ""
            )
        )
    if cols:
        print(
            f"   CasADi+IPOPT Hermite-Simpson, {col['intervals']} intervals, from the cubic: "
            f"J {col['cost']:.4f} "
            f"({col['status']}, {col['iterations']} iterations), build + solve {col['time_s']:.3f} s "
            f"(median of {len(cols)}; last: build {col['build_time_s']:.3f} s "
            f"+ solve {col['solve_time_s']:.3f} s)"
        )


def ur5_section(report: dict) -> None:
    problem = Problem(robots.load("ur5"), UR5_Q0, UR5_QF, tf=2.0)
    r = auto_row(solve(problem, terms="auto"))
    k2 = next(row["cost"] for row in r["cost_by_terms"] if row["terms"] == 2)
    col = collocation(problem, solve(problem).trajectory)  # from our K = 2 plan, as in the issue
    target = col["cost"] if col else UR5_COLLOCATION
    r["collocation_from_k2"] = col
    r["gap_closed"] = (k2 - r["cost"]) / (k2 - target)
    report["ur5_auto"] = r
    print("2. ur5 (README move, URDF limits), terms=auto")
    print_table("ur5", r["cost_by_terms"])
    print(
        f"   -> K = {r['terms']}, J = {r['cost']:.2f} ({r['status']}), {r['time_s']:.1f} s; "
        f"gap K=2 {k2:.2f} -> "
        f"collocation {target:.2f} closed {100 * r['gap_closed']:.1f} %"
    )
    if col:
        print(
            f"   CasADi+IPOPT from our K = 2 plan: J {col['cost']:.2f} ({col['status']}, worst violation "
            f"{100 * col['worst_relative_violation']:.2f} % of a limit), {col['time_s']:.1f} s"
        )


def arm_problem(directory: Path) -> Problem:
    path = directory / "three_link.urdf"
    path.write_text(three_link_urdf())
    robot = robots.load(str(path))
    # The tests' case at K = 3 on 201 samples: about 0.2 s a start, start 10 a slow one (105 iterations).
    return Problem(robot, np.deg2rad(ARM_Q0_DEG), np.deg2rad(ARM_QF_DEG), tf=1.5, terms=3, samples=201)


def _burn(_: object = None) -> float:
    clock, total = time.perf_counter(), 0
    for i in range(3_000_000):
        total += i
    return time.perf_counter() - clock


def capacity() -> float:
    """The parallel speed-up 2 processes get right now: 2 x one loop's time / the wall of two at once."""
    from concurrent.futures import ProcessPoolExecutor

    one = _burn()
    with ProcessPoolExecutor(2) as pool:
        pool.submit(_burn).result()
        clock = time.perf_counter()
        list(pool.map(_burn, range(2)))
        both = time.perf_counter() - clock
    return 2 * one / both


def wait_for_capacity(wait_s: float, wanted: float = IDLE_CAPACITY) -> float:
    """The capacity now; first waiting up to ``wait_s`` for the other users to leave 2 cores free."""
    deadline = time.perf_counter() + wait_s
    now = capacity()
    while now < wanted and time.perf_counter() < deadline:
        time.sleep(5.0)
        now = capacity()
    return now


def child(urdf: str, starts: int) -> None:
    """--child: in a fresh process, the first and the second 2-worker multi-start (JSON on stdout)."""
    robot = robots.load(urdf)
    problem = Problem(robot, np.deg2rad(ARM_Q0_DEG), np.deg2rad(ARM_QF_DEG), tf=1.5, terms=3, samples=201)
    out = []
    for _ in range(2):
        clock = time.perf_counter()
        res = solve(problem, starts=starts, seed=0, workers=2)
        out.append({"wall_s": time.perf_counter() - clock, "costs": [s.cost for s in res.starts]})
    print(json.dumps(out))


def timed_solve(problem: Problem, **kwargs):
    clock = time.perf_counter()
    res = solve(problem, **kwargs)
    return res, time.perf_counter() - clock


def multistart(directory: Path, starts: int, repeats: int, wait_idle_s: float = 0.0) -> dict:
    """Repeats of: the starts serially (with and without budget), on 2 workers between 3 + 3 cubic starts.

    Each repeat's ratios use that repeat's times only (the other users come and go);
    its capacity is the lower of the ones measured just before and just after it.
    """
    problem = arm_problem(directory)
    cmd = [sys.executable, __file__, "--child", str(directory / "three_link.urdf"), str(starts)]
    solve(problem, starts=2, seed=0, workers=2)  # this process's forkserver is up: "warm" from here on
    rows, floor = [], ms.LIMIT_FLOOR
    with WorkerPool(2) as pool:  # kept for every repeat, as a program planning many moves would
        solve(problem, starts=2, seed=0, pool=pool)  # its processes are up and have loaded the robot
        for _ in range(repeats):
            row, (serial, unbudgeted, warm, kept, fresh) = _multistart_repeat(
                problem, starts, cmd, pool, wait_idle_s, floor
            )
            rows.append(row)
    quiet = max(rows, key=lambda r: r["capacity"])
    costs = [s.cost for s in serial.starts]
    same = costs == [s.cost for s in warm.starts] == fresh[0]["costs"] == fresh[1]["costs"]
    same = same and costs == [s.cost for s in kept.starts]
    cubic = solve(problem)
    return {
        "starts": starts,
        "repeats": rows,
        "quietest_repeat": quiet,
        "median_ratios": {k: float(np.median([r[k] for r in rows])) for k in rows[0] if "_to_" in k},
        "cubic_cost": cubic.cost,
        "cubic_iterations": cubic.nit,
        "best_cost": warm.cost,
        "message": warm.message,
        "start_rows": [s.to_dict() for s in serial.starts],
        "sum_start_solve_s": sum(s.solve_time_s for s in serial.starts),
        "sum_start_solve_no_budget_s": sum(s.solve_time_s for s in unbudgeted.starts),
        "same_plan_budget_or_not": unbudgeted.cost == serial.cost,
        "same_for_1_and_2_workers": same,
        "distinct_costs": sorted({round(s.cost, 2) for s in serial.starts if s.status == "success"}),
    }


def _multistart_repeat(problem, starts, cmd, pool, wait_idle_s, floor) -> tuple[dict, tuple]:
    """One repeat of :func:`multistart`: its row of times and ratios, and its Results."""
    before = wait_for_capacity(wait_idle_s)
    serial, serial_s = timed_solve(problem, starts=starts, seed=0, workers=1)
    ms.LIMIT_FLOOR = 0  # no budget: every start runs to its end
    unbudgeted, no_budget_s = timed_solve(problem, starts=starts, seed=0, workers=1)
    ms.LIMIT_FLOOR = floor
    # The cubic start's time just before and just after the 2-worker runs: the machine's
    # speed drifts by up to 1.7x within a repeat (0.11-0.20 s in one run).
    cubic = [timed_solve(problem)[1] for _ in range(3)]
    warm, warm_s = timed_solve(problem, starts=starts, seed=0, workers=2)
    kept, pool_s = timed_solve(problem, starts=starts, seed=0, pool=pool)
    cubic += [timed_solve(problem)[1] for _ in range(3)]
    cubic_s = float(np.median(cubic))
    fresh = json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)
    cold_s = fresh[0]["wall_s"]
    row = {"capacity": min(before, capacity()), "cubic_s": cubic_s, "serial_s": serial_s,
           "serial_no_budget_s": no_budget_s, "warm_s": warm_s, "pool_s": pool_s,
           "cold_s": cold_s}  # fmt: skip
    for key in ("serial_no_budget", "serial", "cold", "warm", "pool"):
        row[f"{key}_to_16_cubic"] = row[f"{key}_s"] / (starts * cubic_s)
        row[f"{key}_to_serial"] = row[f"{key}_s"] / serial_s
    return row, (serial, unbudgeted, warm, kept, fresh)


def multistart_section(report: dict, starts: int, repeats: int, wait_idle_s: float) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        m = multistart(Path(tmp), starts, repeats, wait_idle_s)
    report["multistart"] = m
    n = starts
    print(
        f"3. Multi-start, 3-link vertical arm (K = 3, 201 samples): cubic start J {m['cubic_cost']:.2f} "
        f"({m['cubic_iterations']} iterations), best of {n} {m['best_cost']:.2f}; "
        f"optima {m['distinct_costs']}"
    )
    print(
        f"   {n}xC: {n} x the cubic start's time (median of 3 just before and 3 just after the 2-worker "
        f"run); S: the {n} starts one after the other (budget on); cap: speed-up 2 processes got in a "
        "pure-Python loop around the repeat"
    )
    c = f"/{n}xC"
    print(
        f"   cap   cubic   serial ({c})  no budget ({c} /S)  workers=2 ({c} /S)  kept pool ({c} /S)  "
        f"first call ({c} /S)"
    )
    for r in m["repeats"]:
        cells = [
            f"{r['capacity']:.2f}  {r['cubic_s']:.3f}  {r['serial_s']:5.2f} ({r['serial_to_16_cubic']:.2f})"
        ]
        for key in ("serial_no_budget", "warm", "pool", "cold"):
            cells.append(f"{r[key + '_s']:5.2f} ({r[key + '_to_16_cubic']:.2f} {r[key + '_to_serial']:.2f})")
        print("   " + "      ".join(cells))
    q, med = m["quietest_repeat"], m["median_ratios"]
    for key, label in (("warm", "workers=2 (a new pool per call)"), ("pool", "a kept WorkerPool(2)")):
        print(
            f"   {label}, quietest repeat (cap {q['capacity']:.2f}): {q[key + '_to_16_cubic']:.2f} x {n}xC, "
            f"{q[key + '_to_serial']:.2f} x S; medians {med[key + '_to_16_cubic']:.2f}, "
            f"{med[key + '_to_serial']:.2f}"
        )
    print(
        f"   sum of the starts' solve times: {m['sum_start_solve_s']:.2f} s (no budget "
        f"{m['sum_start_solve_no_budget_s']:.2f} s, same plan: {m['same_plan_budget_or_not']}); "
        f"same plan on 1 and 2 workers: {m['same_for_1_and_2_workers']}"
    )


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


def batch_arm(count: int) -> dict:
    """``count`` seeded ur5 moves (meshes load in 1 s): workers=1, workers=2, a kept pool's second call."""
    import planner
    from benchmarks.common.moves import random_moves

    robot = robots.load("ur5")
    docs = [Problem(robot, q0, qf, tf=2.0).to_dict() for q0, qf in random_moves(robot, count, 3)]
    out: dict = {"robot": "ur5", "problems": count}
    runs = {}
    for key, kwargs in (("serial", {"workers": 1}), ("workers_2", {"workers": 2})):
        clock = time.perf_counter()
        runs[key] = planner.batch(docs, **kwargs)
        out[f"{key}_wall_s"] = time.perf_counter() - clock
    with WorkerPool(2) as pool:
        clock = time.perf_counter()
        planner.batch(docs, pool=pool)
        out["pool_first_wall_s"] = time.perf_counter() - clock
        clock = time.perf_counter()
        runs["pool"] = planner.batch(docs, pool=pool)
        out["pool_wall_s"] = time.perf_counter() - clock
    out["sum_solve_s"] = sum(i.solve_time_s for i in runs["serial"])
    out["identical_costs"] = len({tuple(i.cost for i in items) for items in runs.values()}) == 1
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="no ur5, 8 starts, 1 repeat, 4 batch problems")
    parser.add_argument(
        "--repeats", type=int, default=5, help="interleaved Example 1 and multi-start runs (medians)"
    )
    parser.add_argument(
        "--wait-idle", type=float, default=0.0, metavar="S",
        help=f"before each multi-start repeat, wait up to S s for a capacity of {IDLE_CAPACITY}x",
    )  # fmt: skip
    parser.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child[0], int(args.child[1]))
        return
    report: dict = {"machine": machine()}
    example1_section(report, 1 if args.quick else args.repeats)
    if not args.quick:
        ur5_section(report)
    multistart_section(report, 8 if args.quick else STARTS, 1 if args.quick else args.repeats, args.wait_idle)
    b = batch_overhead(4 if args.quick else 12)
    report["batch"] = b
    print(
        f"4. Batch of {b['problems']}: local 2 workers {b['local_wall_s']:.2f} s "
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
    a = batch_arm(4 if args.quick else 8)
    report["batch_ur5"] = a
    print(
        f"5. Batch of {a['problems']} ur5 moves ({a['sum_solve_s']:.2f} s of solving): workers=1 "
        f"{a['serial_wall_s']:.2f} s, workers=2 {a['workers_2_wall_s']:.2f} s, a kept WorkerPool(2) "
        f"{a['pool_first_wall_s']:.2f} s on its first call and {a['pool_wall_s']:.2f} s on the next; "
        f"same costs: {a['identical_costs']}"
    )
    report["machine"]["load_average_end"] = os.getloadavg()
    out = ROOT / "benchmarks" / "results" / "terms_starts.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1, default=float) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
