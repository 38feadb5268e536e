"""The paper's Example 2: a plan that a simplified controller can follow (Figures 7-10).

Two-link arm of Figure 1, (0, 30) deg to (120, 60) deg at rest, tf = 1 s. The cubic
polynomial plan is driven open loop by the torques of two simplified models (no
Coriolis; no Coriolis and no centrifugal) into the full model (Figure 7/8), then the
plan is optimised to minimise eq. (18), J = 100 |theta(tf) - theta*(tf)|^2 +
int |theta - theta*|^2 dt (Figure 9/10).

    python examples/paper_example2.py [--maxiter N] [--samples N] [--out-dir DIR]

With ``--out-dir`` each optimised plan is saved as a trajectory file holding the
simulated actual motion, for ``fourier-plan plot`` / ``replay``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import robots
from planner.dynamics.simplified import SimplifiedDynamics
from planner.dynamics.simulate import simulate
from planner.model.problem import Problem
from planner.nlp.program import NLP
from planner.solvers.mismatch import solve_mismatch

CASES = (("coriolis",), ("coriolis", "centrifugal"))


def degrees(values: np.ndarray) -> str:
    return " ".join(f"{v:9.4f}" for v in np.degrees(values))


def neglected_peak(robot: robots.Robot, trajectory, neglect: tuple[str, ...]) -> float:
    """Largest neglected torque [N m] along a plan: what the simplified controller leaves out."""
    t = np.linspace(trajectory.t0, trajectory.tf, 201)
    terms = SimplifiedDynamics(robot).components(trajectory(t, 0), trajectory(t, 1), trajectory(t, 2))
    return float(np.max(np.abs(sum(getattr(terms, name) for name in neglect))))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maxiter", type=int, default=200, help="cost evaluations per optimisation")
    parser.add_argument("--samples", type=int, default=101, help="odd number of samples")
    parser.add_argument("--out-dir", type=Path, help="save the optimised plans here")
    args = parser.parse_args(argv)

    robot = robots.load("two-link")
    problem = Problem(
        robot, np.radians([0.0, 30.0]), np.radians([120.0, 60.0]), tf=1.0, terms=2, samples=args.samples
    )
    nlp = NLP(problem)
    cubic = nlp.trajectory(nlp.initial_guess())  # the paper's cubic polynomial plan

    print("Open loop (Figure 7/8): cubic plan, simplified-model torques drive the full model")
    print(f"{'model':<36}{'final error [deg]':<22}{'RMS error [deg]'}")
    for neglect in CASES:
        model = SimplifiedDynamics(robot, neglect)
        sim = simulate(robot, cubic, model, samples=args.samples)
        print(f"{model.label:<36}{degrees(sim.final_error):<22}{degrees(sim.rms_error)}")

    print("\nClosed loop (Figure 9/10): plan optimised for eq. (18), w = 100")
    for neglect in CASES:
        result = solve_mismatch(problem, neglect, maxiter=args.maxiter)
        print()
        print(result.summary())
        before = neglected_peak(robot, result.initial_trajectory, neglect)
        after = neglected_peak(robot, result.trajectory, neglect)
        print(f"peak neglected torque along the plan: cubic {before:.3g} N m, optimised {after:.3g} N m")
        if args.out_dir is not None:
            path = args.out_dir / f"example2_no_{'_'.join(neglect)}.json"
            result.to_result().save(path)
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
