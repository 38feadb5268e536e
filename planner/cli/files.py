"""The ``check``, ``export`` and ``retime`` subcommands: problem files and trajectory files.

fourier-plan check PROBLEM.toml                       validate without solving
fourier-plan export TRAJ.json --rate HZ --format csv|npz|ros --out FILE
fourier-plan retime TRAJ.json (--tf T | --to-limits) [--robot R] --out FILE
"""

from __future__ import annotations

import argparse
import json
import sys

from planner.cli.args import parse_values
from planner.cli.commands import check_outputs
from planner.cli.search import SEARCH_KEYS
from planner.exceptions import InvalidInputError

EXIT_OK = 0


def add_trajectory_input(p: argparse.ArgumentParser) -> None:
    """The trajectory file a command reads, and ``--robot`` to look at it with another model."""
    p.add_argument("trajectory", metavar="TRAJ.json", help="trajectory file (fourier-plan plan --out)")
    p.add_argument("--robot", help="robot spec overriding the one the file names (same joints)")


def add_limit_values(g) -> None:
    """--torque-limit, --velocity-limit, --accel-limit, --jerk-limit: one value or one per joint."""
    g.add_argument(
        "--torque-limit", nargs="+", metavar="T", help="|tau| limits [N m]: one or per joint, inf = none"
    )
    for name, metavar, what, unit in (
        ("velocity", "V", "qd", "rad/s"), ("accel", "A", "qdd", "rad/s^2"), ("jerk", "J", "qddd", "rad/s^3"),
    ):  # fmt: skip
        g.add_argument(
            f"--{name}-limit", nargs="+", metavar=metavar,
            help=f"|{what}| limits [{unit}; {unit.replace('rad', 'deg')} with --degrees]: one or per joint",
        )  # fmt: skip


def add_check_parser(sub) -> None:
    """``check PROBLEM.toml``: parse and validate a problem file, solve nothing."""
    p = sub.add_parser(
        "check",
        help="validate a problem file (TOML or JSON) without solving it",
        description="Read a problem file, load its robot and check every value, without solving. "
        "Prints 'ok: ROBOT, n joints, ...' and exits 0, or prints one line naming the key, the value "
        "and what is allowed, and exits 2. The format is described in docs/problem-files.md.",
    )
    p.add_argument("problem", metavar="PROBLEM.toml", help="problem file (.toml, or .json)")
    p.set_defaults(func=cmd_check)


def cmd_check(args: argparse.Namespace) -> int:
    """Validate a problem file; the constraints are built too (obstacles clear of the start, ...)."""
    from planner.cli.problem_files import read_spec
    from planner.nlp.assembly import problem_constraints, problem_costs, problem_equalities
    from planner.solvers.dispatch import METHODS, check_options
    from planner.solvers.necessary import impossible

    spec = read_spec(args.problem)
    problem = spec.build()
    search = {k: spec.solver.pop(k) for k in SEARCH_KEYS if k in spec.solver}
    solver = {"method": METHODS[0], "maxiter": None, "tol": None, "refine": 0, "resample": 0, **spec.solver}
    try:
        check_options(**solver)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{args.problem}: {exc}") from None
    try:
        costs = problem_costs(problem)
        constraints = problem_constraints(problem)
        equalities = problem_equalities(problem)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{args.problem}: {exc}") from None
    print("ok: " + describe(problem, costs, constraints + equalities, search))
    never = impossible(problem, constraints)
    if never is not None:  # a valid file, yet no plan can meet its limits: say so before any solve
        print(f"fourier-plan: check: warning: {never}", file=sys.stderr)
    return EXIT_OK


def describe(problem, costs: list, constraints: list, search: dict | None = None) -> str:
    """One line: robot, joints, time, terms (K, or "auto" and its settings), samples, costs, constraints."""
    from planner.cli.search import DEFAULT_MAX_TERMS, DEFAULT_TERMS_TOL

    p = problem
    terms = f"K = {p.terms}"
    if (search or {}).get("terms") == "auto":
        top, tol = search.get("max_terms", DEFAULT_MAX_TERMS), search.get("terms_tol", DEFAULT_TERMS_TOL)
        terms = f"K = auto (1..{top}, stop below {tol:g} relative decrease)"
    if p.tf_range is not None:
        time = f"tf free in [{p.tf_range[0]:g}, {p.tf_range[1]:g}] s"
    else:
        time = f"tf {p.tf:g} s"
    names = ", ".join(c.name for c in costs)
    kinds = ", ".join(c.name for c in constraints) or "none"
    return (
        f"{p.robot.source or p.robot.name}, {p.n} joints ({', '.join(p.robot.joints)}), {time}, "
        f"{terms}, {p.samples} samples; costs: {names}; constraints: {kinds}"
    )


def add_export_parser(sub) -> None:
    """``export TRAJ.json --rate HZ --format csv|npz|ros --out FILE``."""
    from planner.model.export import FORMATS

    p = sub.add_parser(
        "export",
        help="sample a trajectory file at a fixed rate for a controller (csv, npz, ROS YAML)",
        description="Evaluate the trajectory's closed form exactly (no interpolation) at t0, "
        "t0 + 1/HZ, ..., tf (tf always included) and write positions, velocities, accelerations and "
        "RNEA torques. csv: a units comment line, a header t,q_<joint>...,qd_<joint>...,qdd_<joint>...,"
        "tau_<joint>...; npz: arrays t, q, qd, qdd, tau, joint_names; ros: YAML in the layout of "
        "trajectory_msgs/JointTrajectory.",
    )
    add_trajectory_input(p)
    p.add_argument("--rate", type=float, required=True, metavar="HZ", help="samples per second [Hz]")
    p.add_argument("--format", choices=FORMATS, help="csv, npz or ros (default: from the --out suffix)")
    p.add_argument("--out", required=True, metavar="FILE", help="file to write (.csv, .npz, .yaml)")
    p.set_defaults(func=cmd_export)


def cmd_export(args: argparse.Namespace) -> int:
    """Write the export; the output path and format are checked before any sampling."""
    from planner.model.export import export, export_format
    from planner.model.result import Result

    fmt = export_format(args.out, args.format)
    check_outputs(args, "out")
    result = Result.load(args.trajectory)
    samples = export(result, args.out, args.rate, fmt=fmt, robot=args.robot)
    print(
        f"wrote {args.out}: {len(samples)} rows at {args.rate:g} Hz, "
        f"t = {samples.t[0]:g}..{samples.t[-1]:g} s"
    )
    return EXIT_OK


def add_retime_parser(sub) -> None:
    """``retime TRAJ.json (--tf T | --to-limits) [--robot R] --out FILE``."""
    p = sub.add_parser(
        "retime",
        help="the same path at another duration, or the shortest one the limits allow",
        description="Scale the trajectory's time exactly (velocities by r, accelerations by r^2, jerks "
        "by r^3 for a speed factor r) and recompute the torques with RNEA (gravity does not scale). "
        "--to-limits finds the shortest duration for which the velocity, acceleration, jerk and torque "
        "limits hold on the dense check grid and names the limit that becomes active. The limits are "
        "the ones the plan was made with (or the URDF's), unless given here.",
    )
    add_trajectory_input(p)
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--tf", type=float, metavar="T", help="new final time [s]")
    how.add_argument("--to-limits", action="store_true", help="shortest duration within the limits")
    p.add_argument("--out", required=True, metavar="FILE", help="write the retimed trajectory file here")
    p.add_argument("--degrees", action="store_true", help="velocity, acceleration, jerk limits in degrees")
    add_limit_values(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_retime)


def cmd_retime(args: argparse.Namespace) -> int:
    """Retime, save, print; exit 1 (file not written) if a limit still fails the dense check."""
    from planner.model.result import Result
    from planner.solvers.retime import retime

    check_outputs(args, "out")
    scale = 3.141592653589793 / 180.0 if args.degrees else 1.0
    limits = {}
    for key, name, factor in (
        ("torque_limits", "torque_limit", 1.0), ("velocity_limits", "velocity_limit", scale),
        ("accel_limits", "accel_limit", scale), ("jerk_limits", "jerk_limit", scale),
    ):  # fmt: skip
        values = parse_values(getattr(args, name), "--" + name.replace("_", "-"))
        if values is not None:
            limits[key] = values * factor
    source = Result.load(args.trajectory)
    result = retime(source, tf=args.tf, to_limits=args.to_limits, robot=args.robot, limits=limits)
    result.extra["retimed"]["from_file"] = str(args.trajectory)
    if result.success:
        result.save(args.out)
    if args.json:
        print(json.dumps(result.summary_dict()))
    else:
        print(result.summary())
        print(f"wrote {args.out}" if result.success else f"not written: {args.out} ({result.status})")
    return EXIT_OK if result.success else 1
