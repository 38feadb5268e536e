"""The one module that knows every kind: a Problem's costs, path constraints and equalities.

Everything else in :mod:`planner.nlp` is one kind each; the solvers only ever ask this
module what a Problem needs (``problem_costs``, ``problem_constraints``,
``problem_equalities``).
"""

from __future__ import annotations

import numpy as np

from planner.model.problem import Problem
from planner.model.targets import ViaPoint
from planner.nlp.bounds import SampleBounds
from planner.nlp.costs import (
    Acceleration,
    Duration,
    Effort,
    Energy,
    Jerk,
    Posture,
    Terminal,
    UserIntegral,
    UserTerminal,
)  # fmt: skip
from planner.nlp.distances import distance_constraints
from planner.nlp.equalities import FrameEquality, JointEquality
from planner.nlp.path import PathConstraint


def problem_costs(problem: Problem) -> list:
    """The cost terms a Problem asks for: each built-in term with a weight > 0, then the user's.

    Posture needs a preferred
    posture and terminal its references (default the posture, else qf, else q0; qd 0).
    """
    w = problem.cost_weights
    costs: list = []
    if w["effort"] > 0:
        costs.append(Effort(problem.weights, w["effort"]))
    if w["energy"] > 0:
        costs.append(Energy(w["energy"]))
    if w["jerk"] > 0:
        costs.append(Jerk(w["jerk"]))
    if w["accel"] > 0:
        costs.append(Acceleration(w["accel"]))
    if w["time"] > 0:
        costs.append(Duration(w["time"]))
    if problem.posture is not None and w["posture"] > 0:
        costs.append(Posture(w["posture"], problem.posture))
    if w["terminal"] > 0:
        q_ref = next(
            v for v in (problem.terminal_q, problem.posture, problem.qf, problem.q0) if v is not None
        )
        qd_ref = np.zeros(problem.n) if problem.terminal_qd is None else problem.terminal_qd
        costs.append(Terminal(w["terminal"], q_ref, qd_ref))
    for term in problem.custom_costs:
        costs.append(UserIntegral(term) if hasattr(term, "g") else UserTerminal(term))
    return costs


def _limit_bounds(limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return -limits, limits.copy()


def problem_constraints(problem: Problem) -> list[PathConstraint]:
    """The constraints a Problem asks for, in a fixed order.

    Kinematic limits first, then torques, then distances (obstacles, self-collision).
    Boundary samples that the problem fixes are marked so the solver skips them: q
    at the start (and the end unless the final state is free), qd at both ends,
    qdd where the user fixed it, tau at the start if qdd0 is fixed (at the end if
    qddf and the final configuration are fixed).
    """
    out: list[PathConstraint] = []
    robot, p = problem.robot, problem
    joints = robot.joints
    sliding = tuple(bool(b) for b in robot.prismatic)
    fixed_q_end = not p.free_final
    if p.position_limits and (np.isfinite(robot.lower).any() or np.isfinite(robot.upper).any()):
        out.append(
            SampleBounds(
                "position_limits",
                "q",
                robot.lower,
                robot.upper,
                True,
                fixed_q_end,
                joints=joints,
                prismatic=sliding,
            )
        )
    if p.state_box:
        lo = np.minimum(p.q0, p.qf)
        hi = np.maximum(p.q0, p.qf)
        out.append(SampleBounds("state_box", "q", lo, hi, True, True, joints=joints, prismatic=sliding))
    fixed_a0, fixed_af = p.qdd0 is not None, p.qddf is not None
    kinds = [
        ("velocity_limits", "qd", p.velocity_limits, True, True),
        ("acceleration_limits", "qdd", p.accel_limits, fixed_a0, fixed_af),
        ("jerk_limits", "qddd", p.jerk_limits, False, False),
        ("torque_limits", "tau", p.torque_limits, fixed_a0, fixed_af and fixed_q_end),
    ]
    for name, quantity, limits, start, end in kinds:
        if np.isfinite(limits).any():
            bounds = _limit_bounds(limits)
            out.append(SampleBounds(name, quantity, *bounds, start, end, joints=joints, prismatic=sliding))
    if p.obstacles or p.self_collision:
        out.extend(distance_constraints(p))
    return out


def problem_equalities(problem: Problem) -> list[JointEquality | FrameEquality]:
    """The equality constraints a Problem asks for: goal position/orientation, via points."""
    out: list[JointEquality | FrameEquality] = []
    robot = problem.robot
    goal = problem.goal
    if goal is not None:
        one = np.array([1.0])
        out.append(FrameEquality("goal_position", robot, goal.frame, one, [goal], "position"))
        if goal.has_orientation:
            out.append(FrameEquality("goal_orientation", robot, goal.frame, one, [goal], "orientation"))
    T = problem.tf - problem.t0
    joint_vias = [v for v in problem.via_points if v.q is not None]
    if joint_vias:
        s = np.array([(v.time - problem.t0) / T for v in joint_vias])
        out.append(JointEquality("via_joints", s, np.array([v.q for v in joint_vias])))
    frame_vias = [v for v in problem.via_points if v.target is not None]
    by_frame: dict[str, list[ViaPoint]] = {}
    for v in frame_vias:
        by_frame.setdefault(v.target.frame, []).append(v)
    suffix = len(by_frame) > 1
    for frame, vias in by_frame.items():
        s = np.array([(v.time - problem.t0) / T for v in vias])
        targets = [v.target for v in vias]
        tag = f"[{frame}]" if suffix else ""
        out.append(FrameEquality(f"via_position{tag}", robot, frame, s, targets, "position"))
        oriented = [v for v in vias if v.target.has_orientation]
        if oriented:
            s_o = np.array([(v.time - problem.t0) / T for v in oriented])
            out.append(
                FrameEquality(
                    f"via_orientation{tag}", robot, frame, s_o, [v.target for v in oriented], "orientation"
                )
            )
    return out
