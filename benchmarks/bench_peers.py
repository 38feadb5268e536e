"""Our planner against what a user would pick instead: CasADi/IPOPT collocation and Crocoddyl FDDP.

Run from the repository root (``make bench`` builds the Crocoddyl venv first):

    PYTHONPATH=. OPENBLAS_NUM_THREADS=1 python -m benchmarks.bench_peers [--quick]

Cases (benchmarks/peers/cases.py): the paper's four Example 1 cases (two-link, tf = 1 s:
the cubic guess itself, unconstrained, state constrained, free final time), the README's
ur5 problem and a panda problem (URDF limits), the README's ur5 obstacle case (a sphere,
2 cm clearance), planar chains of 2-32 unit links, and K = 1..8 on Example 1
unconstrained (our default method vs the collocation, which has no K). Solvers: our
default method ("ours"), our slsqp and Nelder-Mead (Example 1 only), each non-default
method stopped after ``--time-limit`` s (Nelder-Mead 120 s) and reported as capped;
CasADi + IPOPT Hermite-Simpson collocation from the cubic guess and warm-started from
our plan; Crocoddyl FDDP / BoxFDDP (in benchmarks/.venv-peers, see
benchmarks/peers/crocoddyl_fddp.py; its dynamics are checked against Pinocchio's ABA
with gravity and RNEA before any timing, and not timed if they differ): its planned
motion (knot states, quintic between them) is judged like the others; its torques
replayed open loop are reported in the status column and the JSON. Free final time and
obstacles are beyond both peers' transcriptions here: they get a row saying so.

Every trajectory is judged by ONE evaluator (benchmarks/common/evaluate.py): effort
by RNEA on a 2001-point Simpson grid, final-state error, worst limit violation on that
grid. Times: one warm-up, then the median of up to ``--repeats`` runs (fewer once the
timed runs add up to ``--budget`` s; the "runs" column says how many), all in this
one run so that the ratios are comparable on a noisy machine. "ratio" is a solver's
time over our default method's. Ours is timed as the whole ``solve`` call (building
its NLP included); the peers' times are their solver calls only, their build times
are listed apart; a warm-started solve needs our plan first. Prints a table, writes
benchmarks/results/peers.json (peers_quick.json with --quick) and, for a full run,
benchmarks/results/peers_scaling.png (time vs joints of the chains, log-log, with
fitted exponents).
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import os
import platform
import signal
import statistics
import subprocess
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make the repository root importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common.evaluate import DEFAULT_POINTS, Case, evaluate
from benchmarks.common.machine import blas_kernels, cpu_model
from benchmarks.peers.cases import CHAIN_ACCEL, TERMS_SWEEP, cases, clearance, fixed_time, peer_limitation
from planner import METHODS, Problem, Trajectory, solve

RESULTS = Path(__file__).parent / "results"
NELDER_MEAD_LIMIT_S = 120.0
COMPARED = ("slsqp", "nelder-mead")  # our other methods in the table (trust-constr: bench_example1)
CUBIC = "cubic (no solve)"
CLEARANCE_POINTS = 501  # instants of the obstacle-clearance check (hpp-fcl distances)


def default_method() -> str:
    """``solve``'s default method: what a user gets without choosing."""
    return inspect.signature(solve).parameters["method"].default


class TimeLimitError(Exception):
    """A solve ran past its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float | None):
    """Raise TimeLimitError in this (main) thread after ``seconds`` of wall time (None: no limit)."""
    if not seconds:
        yield
        return

    def handler(signum, frame):
        raise TimeLimitError

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def timed(run: Callable[[], object], repeats: int, budget_s: float, limit_s: float | None = None):
    """(result, median time [s], times, warm-up time): one warm-up (within ``limit_s``), then up to
    ``repeats`` timed runs until they add up to ``budget_s``. A warm-up longer than the budget
    is the only measurement (times empty): start-up costs are nothing beside it.
    """
    start = time.perf_counter()
    with time_limit(limit_s):
        result = run()
    warmup = time.perf_counter() - start
    times: list[float] = []
    while len(times) < repeats and warmup <= budget_s:
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
        if sum(times) > budget_s:
            break
    return result, statistics.median(times) if times else warmup, times, warmup


def row(case: str, solver: str, ev=None, **kw) -> dict:
    out = {"case": case, "solver": solver, **kw}
    if ev is not None:
        out.update(
            cost=ev.cost,
            objective=ev.objective,
            final_error=ev.final_error,
            final_q_error=ev.final_q_error,
            final_qd_error=ev.final_qd_error,
            worst_violation=ev.worst_relative,
            worst_kind=ev.worst_kind,
            violation=ev.violation,
            relative_violation=ev.relative_violation,
        )
    return out


def methods_for(name: str) -> list[str]:
    """Our methods timed on a case: the default first, slsqp, Nelder-Mead on Example 1 only."""
    default = default_method()
    compared = [m for m in COMPARED if m in METHODS and m != default]
    return [default] + [m for m in compared if m != "nelder-mead" or name.startswith("ex1-")]


def run_cubic(name: str, problem: Problem, args) -> list[dict]:
    """Example 1's cubic case: the cubic polynomial itself (every solver's guess), nothing solved."""
    case = Case.from_problem(name, problem)
    cubic = Trajectory.cubic(case.t0, case.tf, case.q0, case.qf, case.qd0, case.qdf, 0)
    r = row(name, CUBIC, evaluate(case, cubic, args.points), status="the guess, unsolved")
    r.update(iterations=0, time_s=0.0, times_s=[], runs=0, build_s=None)
    print_row(r)
    return [r]


def run_ours(name: str, problem: Problem, args) -> tuple[list[dict], object]:
    rows, default, default_result = [], default_method(), None
    for method in methods_for(name):
        limit = None if method == default else args.time_limit
        if method == "nelder-mead":
            limit = max(limit, NELDER_MEAD_LIMIT_S)  # the paper's simplex: seconds, not milliseconds
        try:
            res, median, times, warmup = timed(
                lambda m=method: solve(problem, method=m), args.repeats, args.budget, limit
            )
        except TimeLimitError:
            rows.append(row(name, f"ours:{method}", status=f"capped: stopped after {limit:g} s"))
            print_row(rows[-1])
            continue
        if method == default:
            default_result = res
        # A free-time plan is judged at the final time it chose.
        judged = fixed_time(problem, res.tf) if problem.free_time else problem
        extra = {"tf": res.tf}
        if problem.obstacles:
            extra["clearance_m"] = clearance(problem, res.trajectory, CLEARANCE_POINTS)
            extra["required_clearance_m"] = problem.clearance
        rows.append(
            row(
                name,
                f"ours:{method}",
                evaluate(Case.from_problem(name, judged), res.trajectory, args.points),
                own_cost=res.cost,
                status=res.status
                + (f", clearance {extra['clearance_m'] * 1e3:.1f} mm" if problem.obstacles else ""),
                iterations=res.nit,
                time_s=median,
                times_s=times,
                warmup_s=warmup,
                runs=len(times),
                build_s=None,
                default=method == default,
                **extra,
            )
        )
        print_row(rows[-1])
    return rows, default_result


def run_terms_sweep(problem: Problem, args) -> list[dict]:
    """Our default method on Example 1 unconstrained for K = 1..8 (the collocation has no K)."""
    case = Case.from_problem("ex1-unconstr", problem)
    out = []
    for k in TERMS_SWEEP:
        p = replace(problem, terms=k)
        res, median, times, _ = timed(lambda p=p: solve(p), args.repeats, args.budget)
        ev = evaluate(case, res.trajectory, args.points)
        out.append(
            {"terms": k, "cost": ev.cost, "final_error": ev.final_error, "status": res.status,
             "iterations": res.nit, "time_s": median, "runs": len(times), "variables": 2 * 2 * k}
        )  # fmt: skip
        print(f"  K={k}: cost {ev.cost:.4f}  {res.status}  iter {res.nit}  {median * 1e3:.1f} ms")
    return out


def run_casadi(name: str, case: Case, ours, args) -> list[dict]:
    from benchmarks.peers.casadi_collocation import Collocation

    col = Collocation(case, intervals=args.intervals, max_wall_time_s=args.peer_time_limit)
    cubic = Trajectory.cubic(case.t0, case.tf, case.q0, case.qf, case.qd0, case.qdf, 0)
    rows = []
    starts = [("casadi-ipopt", cubic)]
    if ours is not None:
        starts.append(("casadi-ipopt:warm", ours.trajectory))
    for solver, start in starts:
        x0 = col.guess(start)
        res, median, times, warmup = timed(lambda x0=x0: col.solve(x0), args.repeats, args.budget)
        rows.append(
            row(
                name,
                solver,
                evaluate(case, col.trajectory(res), args.points),
                own_cost=res.objective,
                status=res.status,
                iterations=res.iterations,
                time_s=median,
                times_s=times,
                warmup_s=warmup,
                runs=len(times),
                build_s=col.build_time_s,
                variables=col.nx,
                constraints=col.ng,
                intervals=args.intervals,
            )
        )
        print_row(rows[-1])
    return rows


def run_crocoddyl(name: str, case: Case, args) -> list[dict]:
    from benchmarks.peers import crocoddyl_client as croc

    if croc.peers_python() is None:
        rows = [row(name, "crocoddyl", status="skipped: no benchmarks/.venv-peers (make bench builds it)")]
        print_row(rows[0])
        return rows
    cubic = Trajectory.cubic(case.t0, case.tf, case.q0, case.qf, case.qd0, case.qdf, 0)
    payload = croc.make_input(
        case, cubic, intervals=args.intervals, repeats=args.repeats, budget_s=args.budget
    )
    try:
        answer = croc.run(payload, timeout_s=args.peer_time_limit + 2 * args.budget + 60.0)
    except subprocess.TimeoutExpired:
        rows = [row(name, "crocoddyl", status=f"timeout > {args.peer_time_limit:g} s (killed)")]
        print_row(rows[0])
        return rows
    gravity = answer["gravity_check"]
    if answer.get("invalid"):  # its dynamics disagree with Pinocchio's: not timed, not judged
        rows = [
            row(
                name,
                "crocoddyl",
                status="INVALID: dynamics differ from Pinocchio ABA/RNEA (not timed)",
                gravity_check=gravity,
                model_check_max_abs_tau=answer["model_check_max_abs_tau"],
                versions=answer["versions"],
            )
        ]
        print_row(rows[0])
        return rows
    ev, replayed, consistency = croc.evaluate_answer(case, answer, args.points)
    ok = gravity["max_abs_vs_aba_with_gravity"] < 1e-8 and answer["model_check_max_abs_tau"] < 1e-8
    own = croc.own_final_error(case, answer)
    status = ("converged" if answer["converged"] else "not converged") if ok else "INVALID: dynamics differ"
    status += f"; open-loop replay: final err {replayed.final_error:.0e}, viol {replayed.worst_relative:.0e}"
    out = row(
        name,
        "crocoddyl",
        ev,
        own_cost=2.0 * answer["cost"] / payload["cost_scale"],  # its 1/2-weighted, scaled costs, all terms
        own_final_error=own,
        status=status,
        iterations=answer["iterations"],
        time_s=answer["solve_time_s"],
        times_s=answer["solve_times_s"],
        warmup_s=answer["warmup_time_s"],
        runs=len(answer["solve_times_s"]),
        build_s=answer["build_time_s"],
        solver_kind=answer["solver"],
        integrator=answer["integrator"],
        intervals=args.intervals,
        gravity_check=gravity,
        model_check_max_abs_tau=answer["model_check_max_abs_tau"],
        open_loop_replay=replayed.to_dict(),
        replay_rnea_vs_applied_torque=consistency,
        versions=answer["versions"],
    )
    print_row(out)
    return [out]


COLUMNS = (
    ("case", "<12"), ("solver", "<18"), ("effort", ">11"), ("objective", ">11"), ("final err", ">9"),
    ("worst viol", ">16"), ("iter", ">5"), ("time [ms]", ">10"), ("runs", ">4"), ("build [ms]", ">10"),
    ("ratio", ">7"),
)  # fmt: skip


def _line(values: list[str], status: str) -> str:
    return " ".join(f"{v:{fmt}}" for v, (_, fmt) in zip(values, COLUMNS)) + f"  {status}"


def print_header() -> None:
    print(_line([name for name, _ in COLUMNS], "status"))


def print_row(r: dict, ratio: float | None = None) -> None:
    if "cost" not in r:
        print(_line([r["case"], r["solver"]] + [""] * (len(COLUMNS) - 2), r["status"]))
        return
    viol = f"{r['worst_kind'] or '-'} {r['worst_violation']:.1e}" if r["worst_violation"] > 0 else "0"
    values = [
        r["case"],
        r["solver"],
        f"{r['cost']:.6g}",
        f"{r['objective']:.6g}",
        f"{r['final_error']:.1e}",
        viol,
        f"{r['iterations']}",
        f"{r['time_s'] * 1e3:.1f}" if r["solver"] != CUBIC else "-",
        f"{r['runs']}" if r["runs"] or r["solver"] == CUBIC else "w",  # w: the warm-up was the only run
        "" if r.get("build_s") is None else f"{r['build_s'] * 1e3:.0f}",
        "" if ratio is None else f"{ratio:.2f}",
    ]
    print(_line(values, r["status"]))


def print_sweep(sweep: list[dict], rows: list[dict]) -> None:
    """The K sub-table: our cost and time per K beside the collocation's (which has no K)."""
    col = next((r for r in rows if r["case"] == "ex1-unconstr" and r["solver"] == "casadi-ipopt"), None)
    if not sweep or col is None or "cost" not in col:
        return
    print(
        f"\nex1-unconstr per K: ours vs casadi-ipopt (cost {col['cost']:.4f}, {col['time_s'] * 1e3:.1f} ms)"
    )
    print(
        f"{'K':>2} {'vars':>4} {'effort':>10} {'vs colloc':>10} {'iter':>5} {'time [ms]':>10} "
        f"{'ratio':>7}  status"
    )
    for s in sweep:
        s["cost_vs_collocation"] = s["cost"] / col["cost"] - 1.0
        s["collocation_time_over_ours"] = col["time_s"] / s["time_s"]
        print(
            f"{s['terms']:>2} {s['variables']:>4} {s['cost']:>10.4f} "
            f"{100 * s['cost_vs_collocation']:>+9.3f}% {s['iterations']:>5} {s['time_s'] * 1e3:>10.1f} "
            f"{s['collocation_time_over_ours']:>7.2f}  {s['status']}"
        )


def _time_cell(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms" if seconds < 10.0 else f"{seconds:.1f} s"


def markdown(document: dict) -> str:
    """The README's tables of a run, from its JSON: every solver per case, the K sweep, the exponents.

    Chains of 2 and 4 joints and the unsolved cubic stay in the JSON only.
    """
    out = [
        "| case | solver | effort J | final err | worst viol | iter | time | runs | ratio | status |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in document["rows"]:
        if r["case"] in ("ex1-cubic", "chain2", "chain4"):
            continue
        if "cost" not in r:
            out.append(f"| {r['case']} | {r['solver']} | | | | | | | | {r['status']} |")
            continue
        viol = f"{r['worst_kind'] or '-'} {r['worst_violation']:.1e}" if r["worst_violation"] > 0 else "0"
        runs = str(r["runs"]) if r["runs"] else "1 (warm-up)"
        ratio = f"{r['ratio_to_ours']:.2f}" if "ratio_to_ours" in r else ""
        out.append(
            f"| {r['case']} | {r['solver']} | {r['cost']:.6g} | {r['final_error']:.0e} | {viol} | "
            f"{r['iterations']} | {_time_cell(r['time_s'])} | {runs} | {ratio} | {r['status']} |"
        )
    sweep = document.get("terms_sweep") or []
    if sweep:
        out += [
            "",
            "| K | variables | our J | vs collocation | iterations | time | collocation time / ours "
            "| status |",
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for k in sweep:
            out.append(
                f"| {k['terms']} | {k['variables']} | {k['cost']:.4f} | "
                f"{100 * k['cost_vs_collocation']:+.3f} % | "
                f"{k['iterations']} | {_time_cell(k['time_s'])} | {k['collocation_time_over_ours']:.2f} | "
                f"{k['status']} |"
            )
    fits = document.get("scaling") or {}
    if fits:
        cells = []
        for solver, f in fits.items():
            big = "" if f.get("exponent_n_ge_8") is None else f" (n^{f['exponent_n_ge_8']:.2f})"
            cells.append(f"{solver} n^{f['exponent']:.2f}{big}")
        out += [
            "",
            "Fitted time exponents over the chains (over 8-32 in brackets): " + ", ".join(cells) + ".",
        ]
    return "\n".join(out)


def add_ratios(rows: list[dict]) -> None:
    for r in rows:
        ours = next((o for o in rows if o["case"] == r["case"] and o.get("default")), None)
        if "time_s" in r and ours is not None:
            r["ratio_to_ours"] = r["time_s"] / ours["time_s"]
            r["objective_vs_ours"] = r["objective"] / ours["objective"] - 1.0


def machine(crocoddyl_versions: dict | None) -> dict:
    import casadi
    import pinocchio
    import scipy

    def git(*cmd: str) -> str:
        try:
            return subprocess.run(["git", *cmd], capture_output=True, text=True, check=False).stdout.strip()
        except OSError:
            return ""

    return {
        "commit": git("rev-parse", "HEAD"),
        "uncommitted_changes": bool(
            git("status", "--porcelain", "--untracked-files=no", "--", ".", ":!benchmarks/results")
        ),
        "cpu": cpu_model(),
        "blas": blas_kernels(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "casadi": casadi.__version__,
        "crocoddyl_venv": crocoddyl_versions,
        "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
        "load_average": list(os.getloadavg()),
    }


def settings(args) -> dict:
    return {
        "default_method": default_method(),
        "methods": list(METHODS),
        "repeats": args.repeats,
        "budget_s": args.budget,
        "time_limit_s": args.time_limit,
        "peer_time_limit_s": args.peer_time_limit,
        "nelder_mead_time_limit_s": NELDER_MEAD_LIMIT_S,
        "intervals": args.intervals,
        "evaluation_points": args.points,
        "chain_accel_factor": CHAIN_ACCEL,
        "compared_methods": [m for m in COMPARED if m in METHODS],
        "clearance_points": CLEARANCE_POINTS,
        "quick": args.quick,
    }


def scaling_plot(rows: list[dict], path: Path, title: str = "") -> dict:
    """Time vs joint count of the chains per solver, log-log, with fitted exponents; the fits.

    A solver's exponent is the least-squares slope of log(time) on log(n) over the chains
    it finished (capped or failed chains are left out and listed in the fit).
    """
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fits = {}
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    chains = [r for r in rows if r["case"].startswith("chain")]
    solvers = dict.fromkeys(r["solver"] for r in chains)
    markers = iter("osD^v<>p*")
    for solver in solvers:
        pts = sorted(
            (int(r["case"][5:]), r["time_s"]) for r in chains if r["solver"] == solver and "time_s" in r
        )
        missing = sorted(int(r["case"][5:]) for r in chains if r["solver"] == solver and "time_s" not in r)
        if len(pts) < 2:
            continue
        n, t = np.array(pts, dtype=float).T
        slope, intercept = np.polyfit(np.log(n), np.log(t), 1)
        big = n >= 8  # the large-n growth alone: small chains are dominated by fixed costs
        slope_big = float(np.polyfit(np.log(n[big]), np.log(t[big]), 1)[0]) if big.sum() >= 2 else None
        fits[solver] = {
            "exponent": float(slope),
            "exponent_n_ge_8": slope_big,
            "joints": n.tolist(),
            "time_s": t.tolist(),
            "left_out": missing,
        }
        note = f"; n={'/'.join(map(str, missing))} not finished" if missing else ""
        big_note = "" if slope_big is None else f" (n>=8: n^{slope_big:.2f})"
        label = f"{solver}: t ~ n^{slope:.2f}{big_note}{note}"
        (line,) = ax.loglog(n, t, marker=next(markers), label=label)
        ax.loglog(n, np.exp(intercept) * n**slope, ":", color=line.get_color(), linewidth=0.8)
    if fits:  # a slope-2 guide through the default method's first point
        ref = fits.get(f"ours:{default_method()}") or next(iter(fits.values()))
        n0, t0 = ref["joints"][0], ref["time_s"][0]
        guide = np.array([2.0, 32.0])
        ax.loglog(
            guide, t0 * (guide / n0) ** 2, "--", color="0.6", linewidth=1.0, label="slope 2 (t ~ n^2) guide"
        )
    ax.set_xlabel("joints n of the planar chain (K = 2, 101 samples / 100 intervals)")
    ax.set_ylabel("solve time [s], median of the runs")
    ax.set_xticks([2, 4, 8, 16, 32], labels=["2", "4", "8", "16", "32"])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_title(title or "Chains: solve time vs joint count (one run, log-log, dotted = fit)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return fits


def plot_title(document: dict) -> str:
    m = document["machine"]
    load = document.get("load_average_at_start", m["load_average"])[0]
    commit = (m.get("commit") or "?")[:7]
    return f"Chains: solve time vs joints, one run at {commit}, {m['cores']} cores, load ~{load:.1f}"


def write_json(document: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(document, indent=1, allow_nan=False) + "\n")
    tmp.replace(path)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="Example 1 and chains of 2 and 4 joints only")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs after the warm-up (5; quick 3)")
    parser.add_argument(
        "--budget", type=float, default=None, help="stop timing after this many s (10; quick 3)"
    )
    parser.add_argument("--time-limit", type=float, default=120.0, help="s allowed to a non-default method")
    parser.add_argument("--peer-time-limit", type=float, default=150.0, help="s allowed to a peer's solve")
    parser.add_argument("--intervals", type=int, default=100, help="collocation / shooting intervals")
    parser.add_argument("--points", type=int, default=DEFAULT_POINTS, help="evaluation grid (odd)")
    parser.add_argument("--no-crocoddyl", action="store_true")
    parser.add_argument("--out", default=None)
    parser.add_argument("--replot", action="store_true", help="redraw the plot from the JSON, no solving")
    parser.add_argument("--markdown", action="store_true", help="print the README tables from the JSON")
    args = parser.parse_args(argv)
    if args.markdown:
        path = Path(args.out) if args.out else RESULTS / "peers.json"
        print(markdown(json.loads(path.read_text())))
        return
    if args.replot:  # the figure of an earlier run, from its own numbers
        path = Path(args.out) if args.out else RESULTS / "peers.json"
        document = json.loads(path.read_text())
        document["scaling"] = scaling_plot(
            document["rows"], RESULTS / "peers_scaling.png", plot_title(document)
        )
        write_json(document, path)
        print(f"redrew {RESULTS / 'peers_scaling.png'} from {path}")
        return
    args.repeats = args.repeats if args.repeats is not None else (3 if args.quick else 5)
    args.budget = args.budget if args.budget is not None else (3.0 if args.quick else 10.0)
    suffix = "_quick" if args.quick else ""
    out = Path(args.out) if args.out else RESULTS / f"peers{suffix}.json"
    started = time.perf_counter()
    load_start = list(os.getloadavg())
    print(f"ours = planner default method '{default_method()}'; methods: {', '.join(METHODS)}")
    print_header()
    rows: list[dict] = []
    document = {"machine": machine(None), "load_average_at_start": load_start, "settings": settings(args)}
    sweep: list[dict] = []
    for name, problem in cases(args.quick):
        if name == "ex1-cubic":
            rows += run_cubic(name, problem, args)
            continue
        mine, ours = run_ours(name, problem, args)
        rows += mine
        limitation = peer_limitation(name, problem)
        if limitation is not None:
            for solver in ("casadi-ipopt", *(() if args.no_crocoddyl else ("crocoddyl",))):
                rows.append(row(name, solver, status=limitation))
                print_row(rows[-1])
            continue
        case = Case.from_problem(name, problem)
        if name == "ex1-unconstr":
            print(f"K sweep on {name}, ours ({default_method()}):")
            sweep = run_terms_sweep(problem, args)
        peers = [("casadi-ipopt", run_casadi, (name, case, ours, args))]
        if not args.no_crocoddyl:
            peers.append(("crocoddyl", run_crocoddyl, (name, case, args)))
        for solver, run, run_args in peers:
            try:
                rows += run(*run_args)
            except Exception as exc:  # one failing peer must not lose the others' numbers
                traceback.print_exc()
                rows.append(row(name, solver, status=f"error: {type(exc).__name__}: {exc}"[:200]))
                print_row(rows[-1])
        write_json({**document, "rows": rows, "partial": True}, out)  # a crash keeps what was measured
    add_ratios(rows)
    print("\nratio = time / ours (planner default); effort and objective (effort + chains' acceleration")
    print(
        "term) by the shared evaluator [N^2 m^2 s]; final err = max(|q(tf)-qf| [rad], |qd(tf)-qdf| [rad/s]);"
    )
    print("worst viol = largest excess / limit on the grid; runs w = one long warm-up run only\n")
    print_header()
    for r in rows:
        print_row(r, r.get("ratio_to_ours"))
    print_sweep(sweep, rows)
    croc_versions = next((r["versions"] for r in rows if "versions" in r), None)
    document = {**document, "machine": machine(croc_versions), "rows": rows, "terms_sweep": sweep}
    if not args.quick:
        png = RESULTS / "peers_scaling.png"
        document["scaling"] = scaling_plot(rows, png, plot_title(document))
        for solver, fit in document["scaling"].items():
            print(f"chains: {solver:<22} time ~ n^{fit['exponent']:.2f}, n >= 8: {fit['exponent_n_ge_8']}")
        print(f"wrote {png}")
    document["wall_time_s"] = time.perf_counter() - started
    write_json(document, out)
    print(f"wrote {out} ({document['wall_time_s']:.0f} s)")


if __name__ == "__main__":
    main()
