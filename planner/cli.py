"""``fourier-plan``: plan optimal joint trajectories from the command line.

Exit codes: 0 success; 1 the plan failed or did not converge (unless
``--accept-unconverged``); 2 bad input. Errors are one line on stderr, never a
traceback.
"""

from __future__ import annotations

import argparse
import json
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


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan, print, optionally save; exit 1 when the plan did not succeed."""
    from planner.solve import solve

    problem = problem_from_args(args)
    result = solve(problem, method=args.method, maxiter=args.maxiter)
    accepted = result.success or args.accept_unconverged
    if args.out and accepted:
        result.save(args.out)
    if args.json:
        print(json.dumps(_summary_json(result)))
    else:
        print(result.summary())
        if args.out:
            print(f"wrote {args.out}" if accepted else f"not written: {args.out} (plan {result.status})")
    if not result.success:
        print(f"fourier-plan: plan {result.status}: {result.message}", file=sys.stderr)
    return EXIT_OK if accepted else EXIT_FAILED


def cmd_robots(args: argparse.Namespace) -> int:
    """List the built-in and example-robot-data robot names."""
    import robots

    print(robots.TWO_LINK_NAME)
    for name in robots.example_robot_names():
        print(name)
    return EXIT_OK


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
    plan.add_argument("--out", help="write the JSON trajectory file here")
    plan.add_argument("--json", action="store_true", help="print one JSON object")
    plan.add_argument(
        "--accept-unconverged", action="store_true", help="exit 0 and write --out even if the plan failed"
    )
    plan.set_defaults(func=cmd_plan)
    rob = sub.add_parser("robots", help="list robot names")
    rob.set_defaults(func=cmd_robots)
    return parser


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


if __name__ == "__main__":
    sys.exit(main())
