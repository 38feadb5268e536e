"""From command-line arguments to a Problem: number lists, limits, obstacles, goals and via points.

Values are radians unless ``--degrees`` (then ``scale`` = pi/180 converts joint values
and rates); positions are metres, torques newton metres, times seconds.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from planner.exceptions import InvalidInputError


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


def problem_from_args(args: argparse.Namespace):
    """Build the Problem the arguments describe: a problem file (flags override it) or the flags alone."""
    import robots
    from planner.cli.problem_files import is_problem_file, problem_from_file
    from planner.model.problem import DEFAULT_TF_MIN_S, Problem

    from_file = is_problem_file(args.robot)
    scale = np.pi / 180.0 if args.degrees else 1.0

    def values(name: str) -> np.ndarray | None:
        v = parse_values(getattr(args, name), f"--{name}")
        return None if v is None else v * scale

    given: dict = {k: v for k in ("q0", "qf", "qd0", "qdf", "qdd0", "qddf") if (v := values(k)) is not None}
    if args.tf_max is not None:
        tf_min = DEFAULT_TF_MIN_S if args.tf_min is None else args.tf_min
        if not args.tf_max > 0:
            raise InvalidInputError(f"--tf-max must be > 0 seconds, got {args.tf_max}")
        given["tf_range"] = (tf_min, args.tf_max)
    elif args.tf_min is not None:
        raise InvalidInputError("--tf-min needs --tf-max (a free final time)")
    if args.tf is not None:
        given["tf"] = args.tf
    if getattr(args, "terms", None) is not None:
        given["terms"] = 1 if args.terms == "auto" else args.terms  # "auto": solve() runs K = 1, 2, ...
    for key in ("samples", "accel_weight", "time_weight"):
        if getattr(args, key, None) is not None:
            given[key] = getattr(args, key)
    if getattr(args, "state_box", False):
        given["state_box"] = True
    if getattr(args, "no_position_limits", False):
        given["position_limits"] = False
    if getattr(args, "fixed_base", False):
        given["fixed_base"] = True
    weights = parse_values(getattr(args, "weights", None), "--weights")
    if weights is not None:
        given["weights"] = weights
    given.update(constraint_options(args, scale, final_required=not from_file))
    if from_file:
        problem, args.file_solver = problem_from_file(args.robot, given, args.joints)
        return problem
    if "q0" not in given:
        raise InvalidInputError("give --q0 (initial joint positions), or a problem file instead of a robot")
    joints = [j.strip() for j in args.joints.split(",") if j.strip()] if args.joints else None
    return Problem(robots.load(args.robot, joints=joints), **given)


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


def constraint_options(args: argparse.Namespace, scale: float = 1.0, final_required: bool = True) -> dict:
    """Problem keyword arguments of the constraint options; commands without them get {}.

    ``scale`` converts user angles to radians (pi/180 with --degrees); torque limits
    and positions in metres are not scaled.
    """
    from planner.model.obstacles import load_obstacles, parse_obstacle
    from planner.model.targets import FrameTarget, ViaPoint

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
    elif final_required and getattr(args, "qf", None) is None and hasattr(args, "goal_position"):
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
