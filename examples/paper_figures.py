"""Regenerate Figures 2-6 of the paper (Example 1) from freshly computed plans.

The two-link arm of Figure 1 moves from (0, 30) deg to (120, 60) deg, at rest at both
ends, each joint a quintic plus K = 2 Fourier terms, minimising the integral of the sum
of squared torques:

    cubic              the cubic polynomial (the initial guess), tf = 1 s
    state constrained  joints kept between their boundary values, tf = 1 s
    unconstrained      tf = 1 s
    free final time    tf free in [0.01, 2] s

Figures: 2 joint displacements and 3 cost integrand (fixed tf), 4 multiple exposures
every 0.1 s (cubic and unconstrained), 5 displacements and 6 integrand (fixed vs free
tf). Run ``python examples/paper_figures.py [OUT_DIR] [--format png|pdf|svg]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import robots
from planner import Problem, Trajectory, solve
from planner.viz.plot import Motion, figure, save_figure

Q0_DEG, QF_DEG = (0.0, 30.0), (120.0, 60.0)
PAPER_COST = {"cubic": 387.5, "state constrained": 341.8, "unconstrained": 122.9, "free final time": 20.7}
DEFAULT_OUT = Path(__file__).resolve().parent / "figures"


def plans() -> dict[str, Motion]:
    """The four trajectories of Example 1, as plottable motions."""
    robot = robots.load("two-link")
    q0, qf = np.radians(Q0_DEG), np.radians(QF_DEG)
    cubic = Trajectory.cubic(0.0, 1.0, q0, qf, np.zeros(2), np.zeros(2), fourier_terms=2)
    out = {"cubic": Motion.from_trajectory(robot, cubic, "cubic")}
    cases = {
        "state constrained": {"state_box": True},
        "unconstrained": {"tf": 1.0},
        "free final time": {"tf_range": (0.01, 2.0)},
    }
    for name, options in cases.items():
        result = solve(Problem(robot, q0, qf, terms=2, **options))
        result.raise_for_status()
        out[name] = Motion.from_result(result, name)
    return out


def write_figures(out_dir: Path, fmt: str = "png") -> dict[str, Path]:
    """Compute the plans and write the five figures into ``out_dir``; return their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    m = plans()
    fixed = [m["cubic"], m["state constrained"], m["unconstrained"]]
    timed = [m["unconstrained"], m["free final time"]]
    specs = {
        "figure2_displacements": (fixed, "position", "Joint displacements, fixed final time (Figure 2)"),
        "figure3_effort": (fixed, "effort", "Cost integrand, fixed final time (Figure 3)"),
        "figure4_strobe": ([m["cubic"], m["unconstrained"]], "strobe", "Multiple exposures (Figure 4)"),
        "figure5_displacements": (
            timed,
            "position",
            "Joint displacements, fixed vs free final time (Figure 5)",
        ),
        "figure6_effort": (timed, "effort", "Cost integrand, fixed vs free final time (Figure 6)"),
    }
    written = {}
    for name, (motions, kind, title) in specs.items():
        written[name] = save_figure(figure(motions, kind, title=title), out_dir / f"{name}.{fmt}")
    print(f"{'trajectory':<18} {'J [N^2 m^2 s]':>14} {'paper':>8} {'tf [s]':>7}")
    for name, motion in m.items():
        print(f"{name:<18} {motion.effort():>14.2f} {PAPER_COST[name]:>8.1f} {motion.trajectory.tf:>7.3f}")
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", nargs="?", type=Path, default=DEFAULT_OUT, help="output folder")
    parser.add_argument("--format", default="png", choices=("png", "pdf", "svg"), help="figure format")
    args = parser.parse_args(argv)
    for path in write_figures(args.out_dir, args.format).values():
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
