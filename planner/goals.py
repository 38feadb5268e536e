"""End-effector goals and via points: what to reach, and the equality constraints that reach it.

A :class:`FrameTarget` names a frame of the URDF and a position [m] (optionally a
rotation): as ``Problem.goal`` it replaces the joint-space final state, whose final
configuration becomes free (paper eq. 3). A :class:`ViaPoint` is a joint
configuration or a frame target to pass at a given time [s].

Each kind becomes an equality constraint r(x) = 0 evaluated at its instants (the
NLP's ``"events"`` grid, exact from the closed form): residuals in [m] for positions,
[rad] for joint values and for orientations (log3 of the rotation error), with exact
Jacobians from Pinocchio's frame Jacobians and ``Jlog3``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError
from planner.kinematics import frame_id, frame_pose, frame_pose_jacobian

if TYPE_CHECKING:
    from planner.nlp import Samples
    from planner.problem import Problem
    from robots import Robot

GOAL_TOLERANCE = 1e-6  # [m] or [rad]: largest error a certified plan may leave


@dataclass(frozen=True)
class FrameTarget:
    """Place frame ``frame`` at ``position`` [m] in the world, with ``rotation`` (3x3) if given."""

    frame: str
    position: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.frame, str) or not self.frame:
            raise InvalidInputError(f"target frame must be a frame name, got {self.frame!r}")
        try:
            p = np.asarray(self.position, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InvalidInputError(f"target position must be 3 numbers [m], got {self.position!r}") from None
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"target position must be 3 finite numbers [m], got {p.tolist()}")
        object.__setattr__(self, "position", p)
        if self.rotation is not None:
            try:
                R = np.asarray(self.rotation, dtype=float)
            except (TypeError, ValueError):
                raise InvalidInputError("target rotation must be a 3x3 rotation matrix") from None
            if R.shape != (3, 3) or not np.all(np.isfinite(R)):
                raise InvalidInputError(f"target rotation must be a 3x3 rotation matrix, got shape {R.shape}")
            if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
                raise InvalidInputError("target rotation is not a rotation matrix (R^T R = I, det R = 1)")
            object.__setattr__(self, "rotation", R)

    @classmethod
    def from_se3(cls, frame: str, placement: pin.SE3) -> FrameTarget:
        """A full-pose target from a pinocchio.SE3 placement."""
        return cls(frame, placement.translation.copy(), placement.rotation.copy())

    @classmethod
    def from_rpy(cls, frame: str, position: np.ndarray, rpy: np.ndarray) -> FrameTarget:
        """A full-pose target with the orientation as roll, pitch, yaw [rad]."""
        try:
            r, p, y = (float(v) for v in np.asarray(rpy, dtype=float).reshape(3))
        except (TypeError, ValueError):
            raise InvalidInputError(f"target rpy must be 3 numbers [rad], got {rpy!r}") from None
        return cls(frame, position, pin.rpy.rpyToMatrix(r, p, y))

    @property
    def has_orientation(self) -> bool:
        """True for a full-pose target."""
        return self.rotation is not None

    def to_dict(self) -> dict:
        """JSON-friendly form: frame, position [m], rotation (3x3 rows) or None."""
        rotation = None if self.rotation is None else self.rotation.tolist()
        return {"frame": self.frame, "position": self.position.tolist(), "rotation": rotation}


@dataclass(frozen=True)
class ViaPoint:
    """Pass joint values ``q`` (n,) [rad], or reach ``target``, at time ``time`` [s].

    Exactly one of ``q`` and ``target`` is given. The time must lie strictly between
    t0 and a fixed tf (checked by the Problem).
    """

    time: float
    q: np.ndarray | None = None
    target: FrameTarget | None = None

    def __post_init__(self) -> None:
        try:
            t = float(self.time)
        except (TypeError, ValueError):
            raise InvalidInputError(
                f"via point time must be a number of seconds, got {self.time!r}"
            ) from None
        if not np.isfinite(t):
            raise InvalidInputError(f"via point time must be finite, got {self.time!r}")
        object.__setattr__(self, "time", t)
        if (self.q is None) == (self.target is None):
            raise InvalidInputError(
                "a via point needs exactly one of q (joint values) or target (a FrameTarget)"
            )
        if self.target is not None and not isinstance(self.target, FrameTarget):
            raise InvalidInputError(
                f"via point target must be a FrameTarget, got {type(self.target).__name__}"
            )
        if self.q is not None:
            try:
                q = np.asarray(self.q, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise InvalidInputError(f"via point q must be numbers, got {self.q!r}") from None
            if not np.all(np.isfinite(q)):
                raise InvalidInputError(f"via point q must be finite, got {q.tolist()}")
            object.__setattr__(self, "q", q)


def _rows(smp: Samples, s: np.ndarray) -> np.ndarray:
    """Indices of the instants ``s`` in the samples (they are part of the events grid)."""
    idx = np.clip(np.searchsorted(smp.s, s - 1e-12), 0, len(smp.s) - 1)
    if not np.allclose(smp.s[idx], s, atol=1e-12, rtol=0):
        raise ValueError("equality constraints need samples on the NLP's 'events' grid")
    return idx


@dataclass(frozen=True)
class JointEquality:
    """q(s_k) = q_k at normalised instants s_k, residual [rad] per joint."""

    name: str
    s: np.ndarray
    targets: np.ndarray  # (k, n)
    tolerance: float = GOAL_TOLERANCE
    unit: str = "rad"

    def residuals(self, smp: Samples) -> np.ndarray:
        """q(s_k) - q_k, flattened (k n,)."""
        return (smp.q[_rows(smp, self.s)] - self.targets).ravel()

    def jacobian(self, smp: Samples) -> np.ndarray:
        """d residuals / dx, (k n, nx)."""
        jac = smp.jacobian("q")[_rows(smp, self.s)]
        return jac.reshape(-1, jac.shape[2])

    def errors(self, smp: Samples) -> np.ndarray:
        """Largest joint error at each instant (k,) [rad]."""
        return np.abs(self.residuals(smp).reshape(len(self.s), -1)).max(axis=1)

    def describe(self, smp: Samples) -> str:
        """One line on the worst miss: which instant and by how much."""
        err = self.errors(smp)
        k = int(np.argmax(err))
        t = smp.t[_rows(smp, self.s)][k]
        return f"{self.name}: the joints miss the via point by up to {err[k]:.3g} rad (t = {t:.3g} s)"


class FrameEquality:
    """Frame position [m] (or orientation [rad], log3) equals its target at instants s_k.

    ``part`` is "position" or "orientation". Owns one pinocchio Data for its
    forward kinematics; the instants are few (goal and via points), so each is a
    single FK and frame-Jacobian call.
    """

    def __init__(
        self,
        name: str,
        robot: Robot,
        frame: str,
        s: np.ndarray,
        targets: list[FrameTarget],
        part: str,
        tolerance: float = GOAL_TOLERANCE,
    ) -> None:
        if part not in ("position", "orientation"):
            raise ValueError(f"part must be position or orientation, got {part!r}")
        self.name, self.robot, self.frame, self.part = name, robot, frame, part
        self.fid = frame_id(robot, frame)
        self.s = np.asarray(s, dtype=float)
        self.targets = list(targets)
        self.tolerance = tolerance
        self.unit = "m" if part == "position" else "rad"
        self.data = robot.model.createData()

    def _residual(self, pose: pin.SE3, target: FrameTarget) -> np.ndarray:
        if self.part == "position":
            return pose.translation - target.position
        return pin.log3(target.rotation.T @ pose.rotation)

    def residuals(self, smp: Samples) -> np.ndarray:
        """Stacked 3-vectors, one per instant (3 k,)."""
        rows = _rows(smp, self.s)
        out = [
            self._residual(frame_pose(self.robot, self.data, smp.q[r], self.fid), t)
            for r, t in zip(rows, self.targets, strict=True)
        ]
        return np.concatenate(out)

    def jacobian(self, smp: Samples) -> np.ndarray:
        """d residuals / dx (3 k, nx): frame Jacobian (and Jlog3) chained with dq/dx."""
        rows = _rows(smp, self.s)
        dq = smp.jacobian("q")
        out = []
        for r, target in zip(rows, self.targets, strict=True):
            pose, lin, ang = frame_pose_jacobian(self.robot, self.data, smp.q[r], self.fid)
            J = lin if self.part == "position" else pin.Jlog3(target.rotation.T @ pose.rotation) @ ang
            out.append(J @ dq[r])
        return np.vstack(out)

    def errors(self, smp: Samples) -> np.ndarray:
        """Error norm at each instant (k,) in [m] or [rad]."""
        return np.linalg.norm(self.residuals(smp).reshape(len(self.s), 3), axis=1)

    def describe(self, smp: Samples) -> str:
        """E.g. 'goal_position: frame tool0 misses its target position by 0.12 m (t = 1 s)'."""
        err = self.errors(smp)
        k = int(np.argmax(err))
        t = smp.t[_rows(smp, self.s)][k]
        return (
            f"{self.name}: frame {self.frame} misses its target {self.part} by {err[k]:.3g} {self.unit} "
            f"(t = {t:.3g} s)"
        )


def event_instants(problem: Problem) -> np.ndarray:
    """Normalised instants at which equality constraints are evaluated (sorted, unique)."""
    T = problem.tf - problem.t0
    s = [(v.time - problem.t0) / T for v in problem.via_points]
    if problem.goal is not None:
        s.append(1.0)
    return np.unique(np.asarray(s, dtype=float))


def problem_equalities(problem: Problem) -> list:
    """The equality constraints a Problem asks for: goal position/orientation, via points."""
    out: list = []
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
