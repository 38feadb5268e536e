"""The subcommands of ``fourier-plan``: plan, replay, plot, mismatch, robots; each returns an exit code.

Exit codes: EXIT_OK (0) success; EXIT_FAILED (1) the plan failed or did not converge
(unless ``--accept-unconverged``); EXIT_USAGE (2) bad input.
"""

from __future__ import annotations

import argparse
import json
import sys

from planner._files import check_output_path
from planner.cli.args import problem_from_args
from planner.exceptions import InvalidInputError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


def check_outputs(args: argparse.Namespace, *options: str) -> None:
    """Refuse, before any work, an output path (--out, --html, ...) no file can be written to.

    Also two options naming the same file, which would overwrite each other.
    """
    seen: dict[str, str] = {}
    for option in options:
        value = getattr(args, option.replace("-", "_"), None)
        if value is None:
            continue
        path = check_output_path(value, f"--{option}", probe=True)
        key = str(path.resolve())
        if key in seen:
            raise InvalidInputError(f"--{seen[key]} and --{option} both name '{value}'; give two files")
        seen[key] = option


def _report(command: str, result, accepted: bool, args: argparse.Namespace, save, summary) -> None:
    """Save (if accepted), print JSON or the human summary, and say on stderr when it failed."""
    if args.out is not None and accepted:
        save(args.out)
    if args.json:
        print(json.dumps(summary()))
    else:
        print(result.summary())
        if args.out is not None:
            print(f"wrote {args.out}" if accepted else f"not written: {args.out} (plan {result.status})")
    if not result.success:
        print(f"fourier-plan: {command} {result.status}: {result.message}", file=sys.stderr)


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan, print, optionally save; exit 1 when the plan did not succeed."""
    from planner.cli.search import SEARCH_KEYS, scheduler_client, search_options
    from planner.solvers.dispatch import solve

    check_outputs(args, "out", "html", "save-problem")  # every output fails before the solve
    problem = problem_from_args(args)
    file_solver = dict(getattr(args, "file_solver", None) or {})
    search = search_options(args, file_solver)  # with the file's terms = "auto"
    if args.html is not None or args.replay:  # bad viewing options fail before the solve, not after
        from planner.viz import check_html_path, check_replay_options

        check_replay_options(args.speed, None)
        if args.html is not None:
            check_html_path(args.html)
    if args.save_problem is not None:  # before solving: a failing case can be replayed
        from planner._files import write_json_atomic

        saved = {k: search[k] for k in SEARCH_KEYS if k in search}  # terms = "auto" is kept
        write_json_atomic({**problem.to_dict(), **saved}, args.save_problem)
    if args.initial_guess_only:
        return _initial_guess(problem, args)
    options = {k: v for k, v in file_solver.items() if k not in SEARCH_KEYS}
    options.update(
        {k: getattr(args, k) for k in ("method", "maxiter", "resample") if getattr(args, k) is not None}
    )
    options.update(search)
    progress = _progress(args, problem, options)
    with scheduler_client(args.scheduler) as client, progress:
        if client is not None:
            options["client"] = client
        result = solve(problem, **options)
    accepted = result.success or args.accept_unconverged
    kept = accepted or result.status == "time_limit"  # --time-limit: the best point, still written
    _report("plan", result, kept, args, save=result.save, summary=result.summary_dict)
    if args.html is not None or args.replay:
        _show_plan(result, args, kept)
    return EXIT_OK if accepted else EXIT_FAILED


def _progress(args: argparse.Namespace, problem, options: dict):
    """The stderr reporter of the solve; --time-limit and --warm-start go into ``options``.

    One line for what cannot combine: --verbose/--time-limit need a back-end of dispatch.TIMED
    (sqp); --verbose shows one solve, not the starts of --starts N (they run in other processes).
    """
    from planner.cli.progress import Progress, cost_sum, cost_unit
    from planner.cli.search import warm_start_plan
    from planner.solvers.dispatch import TIMED

    method = options.get("method", "sqp")
    starts = options.get("starts", 1)
    timed = method in TIMED  # the back-ends that honour a callback and a time limit
    if (args.verbose or args.time_limit is not None) and not timed:
        flag = "--verbose" if args.verbose else "--time-limit"
        needs = " or ".join(f"--method {m}" for m in TIMED)
        raise InvalidInputError(f"{flag} needs {needs} (the other solvers report no iterations), "
                                f"got --method {method}")  # fmt: skip
    if args.verbose and (starts > 1 or args.scheduler):
        raise InvalidInputError(
            "--verbose prints the iterations of one solve; --starts N runs them in other processes: "
            "drop --verbose (the table of the starts is printed at the end)"
        )
    if args.time_limit is not None:
        options["time_limit"] = args.time_limit
    if args.warm_start is not None:
        options["x0"] = warm_start_plan(args.warm_start, problem, options)
    label = f"solving {starts} starts" if starts > 1 else f"solving ({method})"
    progress = Progress(verbose=args.verbose, quiet=args.quiet, label=label, unit=cost_unit(problem),
                        terms=cost_sum(problem))  # fmt: skip
    if starts == 1 and not args.scheduler and timed:
        options["callback"] = progress.callback
    return progress


def _initial_guess(problem, args: argparse.Namespace) -> int:
    """plan --initial-guess-only: report (and with --out write) the initial guess, unsolved."""
    from planner.solvers.dispatch import initial_guess

    result = initial_guess(problem)
    if args.out is not None:
        result.save(args.out)
    print(json.dumps(result.summary_dict()) if args.json else result.summary())
    if args.out is not None and not args.json:
        print(f"wrote {args.out}")
    return EXIT_OK


def _show_plan(result, args: argparse.Namespace, accepted: bool) -> None:
    """plan --html / --replay: look at the plan just made (only if it was accepted, like --out)."""
    out = sys.stderr if args.json else sys.stdout
    if not accepted:
        print(f"not shown: plan {result.status} (use --accept-unconverged to look at it)", file=out)
        return
    if args.html is not None:
        from planner.viz import write_html

        write_html(result, args.html)
        print(f"wrote {args.html}", file=out)
    if args.replay:
        from planner.viz import replay

        replay(result, speed=args.speed, stream=out)


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a trajectory file in the browser, or write it as one HTML file."""
    from planner.model.result import Result
    from planner.viz import check_html_path, replay, write_html

    check_outputs(args, "html")  # before reading: a bad path fails first
    if args.html is not None:
        check_html_path(args.html)
    result = Result.load(args.trajectory)
    if args.html is not None:
        write_html(result, args.html, robot=args.robot, fps=args.fps)
        print(f"wrote {args.html}")
        return EXIT_OK
    replay(result, robot=args.robot, speed=args.speed, loops=args.loops, fps=args.fps)
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw trajectory files into one figure file."""
    from planner.viz.plot import output_format, plot_files

    check_outputs(args, "out")
    output_format(args.out)
    path = plot_files(
        args.trajectories,
        args.out,
        kind=args.kind,
        labels=args.labels,
        interval=args.interval,
        units=args.units,
        title=args.title,
        dpi=args.dpi,
    )
    print(f"wrote {path}")
    return EXIT_OK


def cmd_mismatch(args: argparse.Namespace) -> int:
    """Optimise a plan for a simplified controller (paper Example 2); exit 1 if unconverged."""
    from planner._files import to_json
    from planner.dynamics.simplified import EFFECTS, parse_neglect
    from planner.solvers.mismatch import MismatchCost, solve_mismatch

    check_outputs(args, "out")
    neglect = parse_neglect(args.neglect)
    if not neglect:
        raise InvalidInputError(f"--neglect needs at least one effect; allowed: {', '.join(EFFECTS)}")
    if args.terms == "auto":
        raise InvalidInputError("mismatch needs a number of terms: --terms auto is for plan")
    cost = MismatchCost(args.weight, args.rate_weight, args.final_rate_weight)
    problem = problem_from_args(args)
    options = {
        k: getattr(args, k)
        for k in ("rtol", "atol", "maxiter", "tracking_tol")
        if getattr(args, k) is not None
    }
    result = solve_mismatch(
        problem, neglect, cost=cost, gradient=args.gradient, integrator=args.integrator, **options
    )
    accepted = result.success or args.accept_unconverged
    _report(
        "mismatch", result, accepted, args,
        save=lambda path: result.to_result().save(path), summary=lambda: to_json(result.summary_dict()),
    )  # fmt: skip
    return EXIT_OK if accepted else EXIT_FAILED


def cmd_robots(args: argparse.Namespace) -> int:
    """List the robot names: fixed-base arms first, then floating-base robots, marked."""
    import robots

    fixed, floating = [robots.TWO_LINK_NAME], []
    for name in robots.example_robot_names():
        (floating if robots.has_floating_base(name) else fixed).append(name)
    for name in fixed:
        print(name)
    width = max(len(n) for n in floating) if floating else 0
    for name in floating:
        print(f"{name:<{width}}  (floating base: plan with --fixed-base to weld it to the world)")
    return EXIT_OK
