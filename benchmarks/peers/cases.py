"""The cases of the peer benchmark and what only some solvers can express.

Every case is a ``planner.Problem``; the peers are given the same boundary states,
duration, weights and limits through ``benchmarks.common.evaluate.Case``. Two kinds of
case go beyond the peers' transcriptions here (they get a row saying so):

- free final time (Example 1's fourth case): both peers are written for a fixed
  horizon (a free tf would be one more variable in the collocation, not built);
- obstacles: neither peer is given the robot's collision geometry (the collocation's
  RNEA is symbolic CasADi with no mesh distance; Crocoddyl would need its
  pair-collision residual, soft like its limits).

For an obstacle case :func:`clearance` measures the least distance between the
robot's collision geometry and the obstacles on the evaluation grid, with the
planner's own collision scene (hpp-fcl through Pinocchio).
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

import robots
from benchmarks.common.chain import chain_path
from planner import Problem, Sphere
from planner.model.paper import example1

UR5_MOTION = ([0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3])  # README
PANDA_MOTION = ([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], [0.5, -0.3, -0.3, -1.8, 0.3, 1.9, 0.3])
# README / examples/problems/ur5_obstacle.toml: swing past a sphere near the upper arm.
UR5_OBSTACLE_MOTION = ([-0.6, -1.2, 1.4, -1.8, -1.57, 0.0], [0.6, -1.2, 1.4, -1.8, -1.57, 0.0])
UR5_SPHERE = Sphere(center=[0.011, 0.012, 0.514], radius=0.06)
CHAINS = (2, 4, 8, 16, 32)
QUICK_CHAINS = (2, 4)
CHAIN_BEND_RAD = 2.0  # a chain of n joints: each from 0 to 2/n rad in 2 s
CHAIN_ACCEL = 0.01  # chains' acceleration weight: 0.01 trace(M(q0)^2) / n, see chain_problem
TERMS_SWEEP = tuple(range(1, 9))  # K = 1..8 on Example 1 unconstrained
NOT_FIXED_TF = "not expressed: fixed-horizon transcription (free tf not built)"
NO_OBSTACLES = "not expressed: no collision geometry in this transcription"


def cases(quick: bool) -> list[tuple[str, Problem]]:
    """(name, Problem) of every case; "ex1-cubic" is judged as the cubic guess, unsolved."""
    two_link = robots.load("two-link")
    out = [("ex1-cubic", example1("cubic", two_link)), ("ex1-unconstr", example1("unconstrained", two_link))]
    if not quick:
        out += [
            ("ex1-state", example1("state_constrained", two_link)),
            ("ex1-free-tf", example1("free_time", two_link)),
        ]
        ur5 = robots.load("ur5")
        out.append(("ur5", Problem(ur5, *UR5_MOTION, tf=2.0, terms=2)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            panda = robots.load("panda")
        out.append(("panda", Problem(panda, *PANDA_MOTION, tf=2.0, terms=2)))
        obstacle = Problem(
            ur5, *UR5_OBSTACLE_MOTION, tf=1.5, terms=2, samples=31, accel_weight=1e-3, obstacles=[UR5_SPHERE]
        )
        out.append(("ur5-sphere", obstacle))
    out += [(f"chain{n}", chain_problem(n)) for n in (QUICK_CHAINS if quick else CHAINS)]
    return out


def chain_problem(n: int) -> Problem:
    """Planar chain of n unit links bending by 2/n rad per joint in 2 s, effort + a small regulariser.

    Effort alone is ill-posed on a long chain without gravity: its light outer links
    can turn the heavy inner ones at almost no torque by cyclic shape changes (the
    falling cat), so every solver lands in another of many far-apart local minima
    (on 8 links: cubic 7.6e4, ours 3.2e3, IPOPT 2.6e4 or 1.0e4, Crocoddyl 1.1e3 with
    29 rad/s left at tf). An acceleration weight a = 0.01 trace(M(q0)^2) / n, the
    same for every solver, makes it well posed (same minimum, 0.1 % apart) while the
    effort still halves from the cubic's.
    """
    import pinocchio as pin

    robot = robots.load(str(chain_path(n)))
    M = pin.crba(robot.model, robot.model.createData(), np.zeros(n))
    weight = CHAIN_ACCEL * float(np.trace(M @ M)) / n
    return Problem(robot, np.zeros(n), np.full(n, CHAIN_BEND_RAD / n), tf=2.0, terms=2, accel_weight=weight)


def fixed_time(problem: Problem, tf: float) -> Problem:
    """The same problem with its final time fixed at ``tf`` [s] (to judge a free-time plan)."""
    return replace(problem, tf=float(tf), tf_range=None)


def peer_limitation(name: str, problem: Problem) -> str | None:
    """Why the peers cannot be given this case, or None."""
    if problem.free_time:
        return NOT_FIXED_TF
    if problem.obstacles:
        return NO_OBSTACLES
    return None


def clearance(problem: Problem, trajectory, points: int) -> float:
    """Least distance [m] between robot geometry and obstacles over ``points`` instants."""
    from planner.geometry.scene import CollisionScene

    scene = CollisionScene(problem.robot, tuple(problem.obstacles))
    t = np.linspace(problem.t0, trajectory.tf, points)
    dist, _ = scene.distances(np.asarray(trajectory(t, 0)), np.arange(scene.n_obstacle_pairs))
    return float(np.nanmin(dist))
