"""The goal, via-point and geometry checks of :meth:`planner.model.problem.Problem.validate`."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner._checks import non_negative, real, within
from planner._checks import vector as _vector
from planner.exceptions import InvalidInputError
from planner.model.obstacles import obstacle_from_dict
from planner.model.targets import FrameTarget, ViaPoint

if TYPE_CHECKING:
    from planner.model.problem import Problem

MAX_JOINT_VALUE = 1e6  # |boundary values| beyond this [rad, m, rad/s, ...] are refused: no robot moves so


def validate_goal(self: Problem) -> None:
    """Check and convert the goal, posture and via points of ``self`` (Problem.validate)."""
    n, joints = self.robot.n, self.robot.joints
    if self.goal is not None:
        if not isinstance(self.goal, FrameTarget):
            raise InvalidInputError(f"goal must be a planner.FrameTarget, got {type(self.goal).__name__}")
        self.robot.frame_id(self.goal.frame)
        if self.state_box:
            raise InvalidInputError(
                "state_box needs a joint-space qf; it cannot be used with an end-effector goal"
            )
    if self.posture is not None:
        if self.goal is None:
            raise InvalidInputError(
                "posture needs an end-effector goal (the final configuration is fixed by qf)"
            )
        self.posture = within(
            _vector(self.posture, n, "posture", joints), MAX_JOINT_VALUE, "posture", joints, "rad"
        )
    self.posture_weight = non_negative(self.posture_weight, "posture_weight")
    vias = tuple(self.via_points or ())
    for k, via in enumerate(vias):
        if not isinstance(via, ViaPoint):
            raise InvalidInputError(f"via_points[{k}] must be a planner.ViaPoint, got {via!r}")
        if self.free_time:
            raise InvalidInputError("via points need a fixed final time (tf without tf_range)")
        if not self.t0 < via.time < self.tf:
            raise InvalidInputError(
                f"via_points[{k}] time {via.time:g} s must lie strictly between t0 = {self.t0:g} s "
                f"and tf = {self.tf:g} s"
            )
        if via.q is not None:
            q = within(
                _vector(via.q, n, f"via_points[{k}].q", joints),
                MAX_JOINT_VALUE,
                f"via_points[{k}].q",
                joints,
                "rad",
            )
            if self.position_limits:
                self.robot.check_within_limits(q, f"via_points[{k}].q")
        else:
            self.robot.frame_id(via.target.frame)
    times = [v.time for v in vias]
    if len(set(times)) != len(times):
        raise InvalidInputError(f"via points must have distinct times, got {times}")
    self.via_points = vias


def validate_geometry(self: Problem) -> None:
    """Check and convert the obstacles, clearance and self-collision pairs of ``self``."""
    self.obstacles = tuple(
        obstacle_from_dict(o, f"obstacles[{k}]") for k, o in enumerate(self.obstacles or ())
    )
    self.clearance = real(self.clearance, "clearance", at_least=0.0, noun="distance", unit=" [m]")
    pairs = []
    for pair in self.self_collision or ():
        if isinstance(pair, str) or len(pair) != 2 or not all(isinstance(p, str) for p in pair):
            raise InvalidInputError(f"a self-collision pair must be two link names, got {pair!r}")
        pairs.append((pair[0], pair[1]))
    self.self_collision = tuple(pairs)
