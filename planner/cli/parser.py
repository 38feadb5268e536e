"""The ``fourier-plan`` argument parser: every subcommand and option, with its unit in the help."""

from __future__ import annotations

import argparse

from planner.cli.batch import add_batch_parser
from planner.cli.commands import EXIT_USAGE, cmd_mismatch, cmd_plan, cmd_plot, cmd_replay, cmd_robots
from planner.cli.files import (
    add_check_parser,
    add_export_parser,
    add_limit_values,
    add_retime_parser,
    add_trajectory_input,
)
from planner.cli.progress import add_progress_arguments
from planner.cli.search import add_search_arguments, terms_value
from planner.model.obstacles import CLI_FORMS as CLI_OBSTACLE_FORMS

DESCRIPTION = "plan optimal joint trajectories from the command line."
PLAN_EPILOG = """examples:
  fourier-plan plan two-link --q0 0 30 --qf 120 60 --degrees --tf-max 2 --json
  fourier-plan plan ur5 --q0 0 -1.2 1 -1.4 -1.5 0 --qf 0.6 -1 0.8 -1.2 -1.3 0.3 --tf 2 --out plan.json
  fourier-plan plan examples/problems/ur5_obstacle.toml --tf 2 --out plan.json

progress: --verbose prints one line per iteration to stderr; otherwise a solve longer than 2 s
  shows one progress line there (rewritten in place on a terminal, every 5 s in a log) unless --quiet.
  --time-limit S stops with status time_limit and the best point found, and still writes --out.
  --warm-start PLAN.json starts from a plan of the same robot, joints and number of terms.

exit codes:
  0 success
  1 the plan failed, did not converge or hit --time-limit (--out is then not written unless
    --accept-unconverged; a plan stopped by --time-limit is written)
  2 bad input, reported in one line on stderr
"""
TOP_EPILOG = """Run 'fourier-plan COMMAND --help' for a command's options. Examples:
  fourier-plan plan two-link --q0 0 30 --qf 120 60 --degrees --out plan.json
  fourier-plan check examples/problems/panda_goal.toml
  fourier-plan export plan.json --rate 500 --out plan.csv

exit codes: 0 success, 1 the plan failed or did not converge, 2 bad input (one line on stderr)
"""


def version() -> str:
    """The installed package's version (the source tree's when not installed)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("fourier-planner")
    except PackageNotFoundError:  # pragma: no cover - running from a bare source tree
        return "0.1.0"


class _Parser(argparse.ArgumentParser):
    """argparse with one line, like the commands' own errors (app.main), instead of usage + error.

    Also in a subcommand: "fourier-plan: error: ...", not "fourier-plan plan: error: ...".
    """

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"fourier-plan: error: {message}\n")


def add_motion_arguments(p: argparse.ArgumentParser) -> None:
    """Robot, boundary-condition and time options shared by the planning commands."""
    p.add_argument(
        "robot",
        help="URDF file path, 'two-link', an example-robot-data name, or a problem file (.toml, .json)",
    )
    p.add_argument("--joints", help="comma-separated joints to plan (default: all but grippers)")
    p.add_argument("--q0", nargs="+", metavar="Q", help="initial joint positions (required without a file)")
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
    p.add_argument(
        "--terms", type=terms_value, metavar="K|auto",
        help="Fourier terms per joint (default 2); plan also takes 'auto' (see --max-terms)",
    )  # fmt: skip
    p.add_argument(
        "--fixed-base",
        action="store_true",
        help="plan a floating-base robot with its base welded to the world",
    )
    p.add_argument(
        "--samples", type=int, default=None, metavar="N", help="odd number of samples (default 101)"
    )


def add_constraint_arguments(p: argparse.ArgumentParser) -> None:
    """Limits, obstacles, end-effector goal and via points (options of ``plan``)."""
    g = p.add_argument_group("limits (URDF torque and velocity limits apply unless disabled)")
    add_limit_values(g)
    g.add_argument("--no-torque-limits", action="store_true", help="ignore the URDF effort limits")
    g.add_argument("--no-velocity-limits", action="store_true", help="ignore the URDF velocity limits")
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
    g.add_argument(
        "--goal-rpy",
        nargs=3,
        metavar=("R", "P", "Y"),
        help="final frame roll, pitch, yaw [rad; degrees with --degrees]",
    )
    g.add_argument("--posture", nargs="+", metavar="Q", help="preferred final joint positions for a goal")
    g.add_argument("--posture-weight", type=float, metavar="W", help="weight of the posture cost (default 1)")
    g.add_argument(
        "--via", action="append", metavar="T:Q1,...", help="repeatable: joint positions at time T [s]"
    )
    g.add_argument(
        "--via-position", action="append", metavar="T:X,Y,Z", help="repeatable: frame position at T"
    )


def add_result_outputs(p: argparse.ArgumentParser, what: str, failed: str) -> None:
    """--out, --json, --accept-unconverged of the commands that make a plan (plan, mismatch)."""
    p.add_argument("--out", help=f"write {what} here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--accept-unconverged", action="store_true", help=f"exit 0 and write --out even if {failed}"
    )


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
    add_trajectory_input(p)
    p.add_argument("--speed", type=float, default=1.0, help="playback rate (default 1: real time)")
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML animation instead")
    p.add_argument("--fps", type=int, default=30, help="frames per second (default 30)")
    p.add_argument("--loops", type=int, help="stop after this many passes (default: until Ctrl-C)")
    p.set_defaults(func=cmd_replay)


def add_plot_parser(sub) -> None:
    """The ``plot`` subcommand."""
    from planner.viz.plot import DEFAULT_INTERVAL_S, DPI, FORMATS, KINDS, SPATIAL_EXPOSURES, UNITS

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
    from planner.solvers.dispatch import METHODS

    parser = _Parser(
        prog="fourier-plan", description=f"fourier-plan: {DESCRIPTION}", epilog=TOP_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"fourier-plan {version()}",
                        help="print the version and exit")  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    plan = sub.add_parser(
        "plan", help="plan an optimal point-to-point trajectory", epilog=PLAN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Plan a point-to-point motion: each joint a quintic plus a Fourier series, torques by "
        "RNEA, the cost a Simpson integral. Give a robot and --q0/--qf/--tf..., or a problem file "
        "(docs/problem-files.md) whose values the flags override.",
    )  # fmt: skip
    add_motion_arguments(plan)
    add_constraint_arguments(plan)
    plan.add_argument("--state-box", action="store_true", help="keep each joint between its q0 and qf")
    plan.add_argument("--no-position-limits", action="store_true", help="ignore URDF position limits")
    plan.add_argument("--weights", nargs="+", metavar="W", help="per-joint effort weights")
    plan.add_argument("--accel-weight", type=float, help="weight of int |qdd|^2 dt (default 0)")
    plan.add_argument("--time-weight", type=float, help="cost per second of motion (default 0)")
    plan.add_argument("--method", choices=METHODS, help="solver (default sqp)")
    plan.add_argument("--maxiter", type=int, help="solver iteration limit")
    plan.add_argument(
        "--resample", type=int, metavar="R",
        help="if the dense check still fails, re-solve up to R times with the samples doubled",
    )  # fmt: skip
    add_result_outputs(plan, "the JSON trajectory file", "the plan failed")
    plan.add_argument(
        "--initial-guess-only", action="store_true",
        help="do not solve: write the initial guess (the cubic) as the trajectory file (with --out)",
    )  # fmt: skip
    plan.add_argument(
        "--save-problem", metavar="FILE", help="also save the problem (planner.io.load_problem)"
    )
    plan.add_argument(
        "--html", metavar="OUT.html", help="also write the plan as a self-contained HTML animation"
    )
    plan.add_argument("--replay", action="store_true", help="then replay it in the browser until Ctrl-C")
    plan.add_argument(
        "--speed", type=float, default=1.0, help="--replay playback rate (default 1: real time)"
    )
    add_search_arguments(plan)
    add_progress_arguments(plan)
    plan.set_defaults(func=cmd_plan)
    add_replay_parser(sub)
    add_plot_parser(sub)
    _add_mismatch_parser(sub)
    add_batch_parser(sub, METHODS)
    rob = sub.add_parser("robots", help="list robot names (fixed-base arms first)")
    rob.set_defaults(func=cmd_robots)
    add_check_parser(sub)
    add_export_parser(sub)
    add_retime_parser(sub)
    return parser


def _add_mismatch_parser(sub) -> None:
    """The ``mismatch`` subcommand: a plan a simplified controller can follow (paper Example 2)."""
    from planner.dynamics.simulate import INTEGRATORS
    from planner.solvers.mismatch import DEFAULT_FINAL_WEIGHT, GRADIENTS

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
    add_result_outputs(mis, "the JSON trajectory file (planned + simulated motion)", "unconverged")
    mis.set_defaults(func=cmd_mismatch)
