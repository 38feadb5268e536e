"""``fourier-plan``: plan optimal joint trajectories from the command line.

Exit codes: 0 success; 1 the plan failed or did not converge (unless
``--accept-unconverged``); 2 bad input. Errors are one line on stderr, never a
traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

import numpy as np

from planner.exceptions import InvalidInputError, PlannerError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message instead of usage + error."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def parse_values(tokens: Sequence[str] | None, what: str) -> np.ndarray | None:
    """Numbers given as separate tokens and/or comma-separated lists."""
    if tokens is None:
        return None
    values = []
    for token in tokens:
        for part in token.replace(",", " ").split():
            try:
                values.append(float(part))
            except ValueError:
                raise InvalidInputError(f"{what}: '{part}' is not a number") from None
    if not values:
        raise InvalidInputError(f"{what} needs at least one number")
    return np.array(values)


def add_motion_arguments(p: argparse.ArgumentParser) -> None:
    """Robot, boundary-condition and time options shared by the planning commands."""
    p.add_argument("robot", help="URDF file path, 'two-link', or an example-robot-data name")
    p.add_argument("--joints", help="comma-separated joints to plan (default: all but grippers)")
    p.add_argument("--q0", nargs="+", required=True, metavar="Q", help="initial joint positions")
    p.add_argument("--qf", nargs="+", metavar="Q", help="final joint positions (or give --goal-position)")
    p.add_argument("--qd0", nargs="+", metavar="V", help="initial velocities (default 0)")
    p.add_argument("--qdf", nargs="+", metavar="V", help="final velocities (default 0)")
    p.add_argument("--qdd0", nargs="+", metavar="A", help="fix the initial accelerations")
    p.add_argument("--qddf", nargs="+", metavar="A", help="fix the final accelerations")
    p.add_argument("--degrees", action="store_true", help="joint values in degrees (deg/s, deg/s^2)")
    time = p.add_mutually_exclusive_group()
    time.add_argument("--tf", type=float, help="fixed final time [s] (default 1)")
    time.add_argument("--tf-max", type=float, help="free final time, at most this [s]")
    p.add_argument("--tf-min", type=float, help="with --tf-max: lower bound of the final time [s]")
    p.add_argument("--terms", type=int, default=2, metavar="K", help="Fourier terms per joint (default 2)")
    p.add_argument(
        "--samples", type=int, default=None, metavar="N", help="odd number of samples (default 101)"
    )


def problem_from_args(args: argparse.Namespace):
    """Build the Problem the motion arguments describe."""
    import robots
    from planner.problem import DEFAULT_SAMPLES, DEFAULT_TF_MIN_S, Problem

    joints = [j.strip() for j in args.joints.split(",") if j.strip()] if args.joints else None
    robot = robots.load(args.robot, joints=joints)
    scale = np.pi / 180.0 if args.degrees else 1.0

    def values(name: str) -> np.ndarray | None:
        v = parse_values(getattr(args, name), f"--{name}")
        return None if v is None else v * scale

    tf_range = None
    if args.tf_max is not None:
        tf_min = DEFAULT_TF_MIN_S if args.tf_min is None else args.tf_min
        tf_range = (tf_min, args.tf_max)
        if not args.tf_max > 0:
            raise InvalidInputError(f"--tf-max must be > 0 seconds, got {args.tf_max}")
    elif args.tf_min is not None:
        raise InvalidInputError("--tf-min needs --tf-max (a free final time)")
    return Problem(
        robot,
        values("q0"),
        values("qf"),
        **constraint_options(args, scale),
        qd0=values("qd0"),
        qdf=values("qdf"),
        qdd0=values("qdd0"),
        qddf=values("qddf"),
        tf=args.tf,
        tf_range=tf_range,
        terms=args.terms,
        samples=DEFAULT_SAMPLES if args.samples is None else args.samples,
        state_box=getattr(args, "state_box", False),
        position_limits=not getattr(args, "no_position_limits", False),
        weights=parse_values(getattr(args, "weights", None), "--weights"),
        accel_weight=getattr(args, "accel_weight", 0.0),
        time_weight=getattr(args, "time_weight", 0.0),
    )


def add_constraint_arguments(p: argparse.ArgumentParser) -> None:
    """Limits, obstacles, end-effector goal and via points (options of ``plan``)."""
    g = p.add_argument_group("limits (URDF torque and velocity limits apply unless disabled)")
    g.add_argument(
        "--torque-limit", nargs="+", metavar="T", help="|tau| limits [N m]: one or per joint, inf = none"
    )
    g.add_argument("--no-torque-limits", action="store_true", help="ignore the URDF effort limits")
    g.add_argument(
        "--velocity-limit", nargs="+", metavar="V", help="|qd| limits [rad/s] (deg/s with --degrees)"
    )
    g.add_argument("--no-velocity-limits", action="store_true", help="ignore the URDF velocity limits")
    g.add_argument("--accel-limit", nargs="+", metavar="A", help="|qdd| limits [rad/s^2]: one or per joint")
    g.add_argument("--jerk-limit", nargs="+", metavar="J", help="|qddd| limits [rad/s^3]: one or per joint")
    g = p.add_argument_group("obstacles (world frame, metres)")
    g.add_argument("--obstacle", action="append", metavar="SPEC", help=f"repeatable: {CLI_OBSTACLE_FORMS}")
    g.add_argument(
        "--obstacles", metavar="FILE", help='JSON list of obstacle dicts ({"type": "sphere", ...})'
    )
    g.add_argument(
        "--clearance", type=float, metavar="M", help="least link-obstacle distance [m] (default 0.02)"
    )
    g.add_argument(
        "--self-collision", action="append", metavar="LINK_A,LINK_B", help="repeatable: keep two links apart"
    )
    g = p.add_argument_group("end-effector goal and via points")
    g.add_argument("--frame", help="end-effector frame of --goal-position and --via-position")
    g.add_argument(
        "--goal-position", nargs=3, metavar=("X", "Y", "Z"), help="final frame position [m]; qf free"
    )
    g.add_argument("--goal-rpy", nargs=3, metavar=("R", "P", "Y"), help="final frame roll, pitch, yaw [rad]")
    g.add_argument("--posture", nargs="+", metavar="Q", help="preferred final joint positions for a goal")
    g.add_argument("--posture-weight", type=float, metavar="W", help="weight of the posture cost (default 1)")
    g.add_argument(
        "--via", action="append", metavar="T:Q1,...", help="repeatable: joint positions at time T [s]"
    )
    g.add_argument(
        "--via-position", action="append", metavar="T:X,Y,Z", help="repeatable: frame position at T"
    )


CLI_OBSTACLE_FORMS = "sphere:x,y,z,r | box:x,y,z,sx,sy,sz[,roll,pitch,yaw] | capsule:ax,ay,az,bx,by,bz,r"


def _limit_option(args: argparse.Namespace, name: str, scale: float) -> object:
    """Problem value of a limit option: None to keep the default, False to disable, else values."""
    if getattr(args, f"no_{name}_limits", False):
        if getattr(args, f"{name}_limit", None) is not None:
            raise InvalidInputError(f"give --{name}-limit or --no-{name}-limits, not both")
        return False
    values = parse_values(getattr(args, f"{name}_limit", None), f"--{name}-limit")
    return None if values is None else values * scale


def _timed(spec: str, what: str, size: int | None) -> tuple[float, np.ndarray]:
    """'T:v1,v2,...' -> (T, values)."""
    time, sep, rest = str(spec).partition(":")
    try:
        t = float(time)
    except ValueError:
        raise InvalidInputError(f"{what} '{spec}' must look like T:v1,v2,... with T a time [s]") from None
    values = parse_values([rest], what) if sep else None
    if values is None or (size is not None and values.size != size):
        n = "values" if size is None else f"{size} values"
        raise InvalidInputError(f"{what} '{spec}' needs a time and {n}: T:v1,v2,...")
    return t, values


def constraint_options(args: argparse.Namespace, scale: float = 1.0) -> dict:
    """Problem keyword arguments of the constraint options; commands without them get {}.

    ``scale`` converts user angles to radians (pi/180 with --degrees); torque limits
    and positions in metres are not scaled.
    """
    from planner.goals import FrameTarget, ViaPoint
    from planner.obstacles import load_obstacles, parse_obstacle

    out: dict = {}
    torque = _limit_option(args, "torque", 1.0)
    velocity = _limit_option(args, "velocity", scale)
    for key, value in (("torque_limits", torque), ("velocity_limits", velocity)):
        if value is not None:
            out[key] = value
    for key, name in (("accel_limits", "accel_limit"), ("jerk_limits", "jerk_limit")):
        values = parse_values(getattr(args, name, None), "--" + name.replace("_", "-"))
        if values is not None:
            out[key] = values * scale
    obstacles = [parse_obstacle(spec) for spec in getattr(args, "obstacle", None) or []]
    if getattr(args, "obstacles", None):
        obstacles += load_obstacles(args.obstacles)
    if obstacles:
        out["obstacles"] = obstacles
    if getattr(args, "clearance", None) is not None:
        out["clearance"] = args.clearance
    pairs = []
    for spec in getattr(args, "self_collision", None) or []:
        names = [v.strip() for v in spec.split(",")]
        if len(names) != 2 or not all(names):
            raise InvalidInputError(f"--self-collision '{spec}' must be two link names: LINK_A,LINK_B")
        pairs.append(tuple(names))
    if pairs:
        out["self_collision"] = pairs
    frame = getattr(args, "frame", None)
    position = getattr(args, "goal_position", None)
    rpy = getattr(args, "goal_rpy", None)
    via_positions = getattr(args, "via_position", None) or []
    if (position is not None or via_positions) and not frame:
        raise InvalidInputError(
            "--goal-position and --via-position need --frame (an end-effector frame name)"
        )
    if rpy is not None and position is None:
        raise InvalidInputError("--goal-rpy needs --goal-position")
    if position is not None:
        p = parse_values(position, "--goal-position")
        if rpy is None:
            out["goal"] = FrameTarget(frame, p)
        else:
            out["goal"] = FrameTarget.from_rpy(frame, p, parse_values(rpy, "--goal-rpy") * scale)
    elif getattr(args, "qf", None) is None and hasattr(args, "goal_position"):
        raise InvalidInputError("give --qf (final joint positions) or --frame with --goal-position")
    if getattr(args, "posture", None) is not None:
        out["posture"] = parse_values(args.posture, "--posture") * scale
    if getattr(args, "posture_weight", None) is not None:
        out["posture_weight"] = args.posture_weight
    vias = []
    for spec in getattr(args, "via", None) or []:
        t, q = _timed(spec, "--via", None)
        vias.append(ViaPoint(t, q=q * scale))
    for spec in via_positions:
        t, p = _timed(spec, "--via-position", 3)
        vias.append(ViaPoint(t, target=FrameTarget(frame, p)))
    if vias:
        out["via_points"] = vias
    return out


def _summary_json(result) -> dict:
    from planner.io import _clean

    return _clean(
        {
            "robot": result.robot,
            "joints": list(result.joints),
            "cost": result.cost,
            "initial_cost": result.initial_cost,
            "tf": result.tf,
            "status": result.status,
            "success": result.success,
            "message": result.message,
            "method": result.method,
            "iterations": result.nit,
            "evaluations": result.nfev,
            "solve_time_s": result.solve_time_s,
            "margins": result.margins,
            "cost_terms": result.cost_terms,
        }
    )


def _report(command: str, result, accepted: bool, args: argparse.Namespace, save, summary) -> None:
    """Save (if accepted), print JSON or the human summary, and say on stderr when it failed."""
    if args.out and accepted:
        save(args.out)
    if args.json:
        print(json.dumps(summary()))
    else:
        print(result.summary())
        if args.out:
            print(f"wrote {args.out}" if accepted else f"not written: {args.out} (plan {result.status})")
    if not result.success:
        print(f"fourier-plan: {command} {result.status}: {result.message}", file=sys.stderr)


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan, print, optionally save; exit 1 when the plan did not succeed."""
    from planner.solve import solve

    problem = problem_from_args(args)
    if args.html or args.replay:  # bad viewing options fail before the solve, not after
        from planner.replay import check_html_path, check_replay_options

        check_replay_options(args.speed, None)
        if args.html:
            check_html_path(args.html)
    if args.save_problem:
        problem.save(args.save_problem)  # before solving: a failing case can be replayed
    result = solve(problem, method=args.method, maxiter=args.maxiter, resample=args.resample)
    accepted = result.success or args.accept_unconverged
    _report("plan", result, accepted, args, save=result.save, summary=lambda: _summary_json(result))
    if args.html or args.replay:
        _show_plan(result, args, accepted)
    return EXIT_OK if accepted else EXIT_FAILED


def _show_plan(result, args: argparse.Namespace, accepted: bool) -> None:
    """plan --html / --replay: look at the plan just made (only if it was accepted, like --out)."""
    out = sys.stderr if args.json else sys.stdout
    if not accepted:
        print(f"not shown: plan {result.status} (use --accept-unconverged to look at it)", file=out)
        return
    if args.html:
        result.to_html(args.html)
        print(f"wrote {args.html}", file=out)
    if args.replay:
        from planner.replay import replay

        replay(result, speed=args.speed, stream=out)


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a trajectory file in the browser, or write it as one HTML file."""
    from planner.io import load_result
    from planner.replay import replay, write_html

    result = load_result(args.trajectory)
    if args.html:
        write_html(result, args.html, robot=args.robot, fps=args.fps)
        print(f"wrote {args.html}")
        return EXIT_OK
    replay(result, robot=args.robot, speed=args.speed, loops=args.loops, fps=args.fps)
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    """Draw trajectory files into one figure file."""
    from planner.plot import plot_files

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
    from planner.io import _clean
    from planner.mismatch import MismatchCost, solve_mismatch
    from planner.simplified import EFFECTS, parse_neglect

    neglect = parse_neglect(args.neglect)
    if not neglect:
        raise InvalidInputError(f"--neglect needs at least one effect; allowed: {', '.join(EFFECTS)}")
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
        save=lambda path: result.to_result().save(path), summary=lambda: _clean(result.summary_dict()),
    )  # fmt: skip
    return EXIT_OK if accepted else EXIT_FAILED


def cmd_robots(args: argparse.Namespace) -> int:
    """List the built-in and example-robot-data robot names."""
    import robots

    print(robots.TWO_LINK_NAME)
    for name in robots.example_robot_names():
        print(name)
    return EXIT_OK


def add_replay_parser(sub) -> None:
    """The ``replay`` subcommand."""
    p = sub.add_parser(
        "replay",
        help="replay a trajectory file in the browser (meshcat) or write it as one HTML file",
        description="Serve the robot on a local meshcat server, print its URL and play the motion "
        "in real time, looping until Ctrl-C; or, with --html, write one self-contained HTML file "
        "(no network needed) with the animation and meshcat's play/pause/time controls. Obstacles, "
        "the end-effector path and a simulated motion in the file's 'extra' are drawn too.",
    )
    p.add_argument("trajectory", help="JSON trajectory file (fourier-plan plan --out)")
    p.add_argument("--robot", help="robot spec overriding the one the file names (same joints)")
    p.add_argument("--speed", type=float, default=1.0, help="playback rate (default 1: real time)")
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML animation instead")
    p.add_argument("--fps", type=int, default=30, help="frames per second (default 30)")
    p.add_argument("--loops", type=int, help="stop after this many passes (default: until Ctrl-C)")
    p.set_defaults(func=cmd_replay)


def add_plot_parser(sub) -> None:
    """The ``plot`` subcommand."""
    from planner.plot import DEFAULT_INTERVAL_S, DPI, FORMATS, KINDS, SPATIAL_EXPOSURES, UNITS

    p = sub.add_parser(
        "plot",
        help="draw trajectory files as figures (.png, .pdf, .svg)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Draw one or more trajectory files, overlaid, into one figure file.\n\nkinds:\n"
        "  history   position, velocity, torque per joint, and the effort integrand (default)\n"
        "  position  joint displacements, boundary values marked (paper Figs. 2, 5)\n"
        "  velocity  joint velocities\n"
        "  torque    joint torques [N m]\n"
        "  effort    cost integrand sum tau^2 with each plan's integral J (paper Figs. 3, 6)\n"
        "  strobe    multiple exposures of the arm every --interval s, one panel per file\n"
        "            (paper Fig. 4); a spatial arm in 3D with its end-effector path\n"
        "  all       history above strobe\n\n"
        "A file with a simulated motion in 'extra' gets it overlaid dashed (planned vs actual).",
    )
    p.add_argument("trajectories", nargs="+", metavar="TRAJ.json", help="JSON trajectory files")
    p.add_argument("--out", required=True, metavar="FIG", help=f"figure file: .{', .'.join(FORMATS)}")
    p.add_argument("--kind", default="history", choices=KINDS, help="what to draw (default history)")
    p.add_argument(
        "--labels", nargs="+", metavar="LABEL", help="one legend label per file (default: file names)"
    )
    p.add_argument(
        "--interval",
        type=float,
        metavar="S",
        help=f"strobe exposure interval [s] (default {DEFAULT_INTERVAL_S}; "
        f"spatial arms: {SPATIAL_EXPOSURES} instants)",
    )
    p.add_argument("--units", default="deg", choices=UNITS, help="joint angle unit (default deg)")
    p.add_argument("--title", help="figure title")
    p.add_argument("--dpi", type=int, default=DPI, help=f"PNG resolution (default {DPI})")
    p.set_defaults(func=cmd_plot)


def build_parser() -> argparse.ArgumentParser:
    """The fourier-plan argument parser with all subcommands."""
    from planner.solve import METHODS

    parser = _Parser(prog="fourier-plan", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    plan = sub.add_parser("plan", help="plan an optimal point-to-point trajectory")
    add_motion_arguments(plan)
    add_constraint_arguments(plan)
    plan.add_argument("--state-box", action="store_true", help="keep each joint between its q0 and qf")
    plan.add_argument("--no-position-limits", action="store_true", help="ignore URDF position limits")
    plan.add_argument("--weights", nargs="+", metavar="W", help="per-joint effort weights")
    plan.add_argument("--accel-weight", type=float, default=0.0, help="weight of int |qdd|^2 dt (default 0)")
    plan.add_argument("--time-weight", type=float, default=0.0, help="cost per second of motion (default 0)")
    plan.add_argument("--method", default="slsqp", choices=METHODS, help="solver (default slsqp)")
    plan.add_argument("--maxiter", type=int, help="solver iteration limit")
    plan.add_argument(
        "--resample", type=int, default=0, metavar="R",
        help="if the dense check still fails, re-solve up to R times with the samples doubled",
    )  # fmt: skip
    plan.add_argument("--out", help="write the JSON trajectory file here")
    plan.add_argument(
        "--save-problem", metavar="FILE", help="also save the problem (planner.io.load_problem)"
    )
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument(
        "--accept-unconverged", action="store_true", help="exit 0 and write --out even if the plan failed"
    )
    plan.add_argument(
        "--html", metavar="OUT.html", help="also write the plan as a self-contained HTML animation"
    )
    plan.add_argument("--replay", action="store_true", help="then replay it in the browser until Ctrl-C")
    plan.add_argument(
        "--speed", type=float, default=1.0, help="--replay playback rate (default 1: real time)"
    )
    plan.set_defaults(func=cmd_plan)
    add_replay_parser(sub)
    add_plot_parser(sub)
    _add_mismatch_parser(sub)
    rob = sub.add_parser("robots", help="list robot names")
    rob.set_defaults(func=cmd_robots)
    return parser


def _add_mismatch_parser(sub) -> None:
    """The ``mismatch`` subcommand: a plan a simplified controller can follow (paper Example 2)."""
    from planner.mismatch import DEFAULT_FINAL_WEIGHT, GRADIENTS
    from planner.simulate import INTEGRATORS

    mis = sub.add_parser(
        "mismatch", help="optimise a plan so a simplified-model controller tracks it (paper eq. 18)"
    )
    add_motion_arguments(mis)
    mis.add_argument(
        "--neglect", required=True, metavar="EFFECTS",
        help="comma-separated effects the controller neglects: coriolis, centrifugal, gravity, coupling",
    )  # fmt: skip
    mis.add_argument(
        "--weight", type=float, default=DEFAULT_FINAL_WEIGHT,
        help=f"weight w of the final error |e(tf)|^2 (default {DEFAULT_FINAL_WEIGHT:g})",
    )  # fmt: skip
    mis.add_argument("--rate-weight", type=float, default=0.0, help="weight of int |e'|^2 dt (default 0)")
    mis.add_argument("--final-rate-weight", type=float, default=0.0, help="weight of |e'(tf)|^2 (default 0)")
    mis.add_argument("--gradient", default="sensitivity", choices=GRADIENTS, help="default sensitivity")
    mis.add_argument("--integrator", default="DOP853", choices=INTEGRATORS, help="default DOP853")
    mis.add_argument("--rtol", type=float, help="integration rtol inside the optimisation (default 1e-8)")
    mis.add_argument("--atol", type=float, help="integration atol inside the optimisation (default 1e-10)")
    mis.add_argument("--maxiter", type=int, help="limit on cost evaluations of the optimiser (default 200)")
    mis.add_argument(
        "--tracking-tol", type=float, metavar="RAD",
        help="stop once sqrt(J/T) is below this [rad] (default 1e-3; 0: never)",
    )  # fmt: skip
    mis.add_argument("--out", help="write the JSON trajectory file (planned + simulated motion) here")
    mis.add_argument("--json", action="store_true", help="print one JSON object")
    mis.add_argument(
        "--accept-unconverged", action="store_true", help="exit 0 and write --out even if unconverged"
    )
    mis.set_defaults(func=cmd_mismatch)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: run a subcommand, turn user errors into one line and exit 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PlannerError as exc:
        print(f"fourier-plan: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. piped into head: stop quietly, like other command-line tools
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - keep interpreter shutdown from flushing
        return 141


if __name__ == "__main__":
    sys.exit(main())
