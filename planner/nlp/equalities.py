"""Equality constraints r(x) = 0 of end-effector goals and via points, with exact Jacobians.

Each :class:`planner.model.targets.FrameTarget` / ``ViaPoint`` becomes an equality evaluated at
its instants (the NLP's ``"events"`` grid, exact from the closed form): residuals in [m]
for positions, [rad] for joint values and for orientations (log3 of the rotation error),
with exact Jacobians from Pinocchio's frame Jacobians and ``Jlog3``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.dynamics.kinematics import frame_id, frame_pose, frame_pose_jacobian
from planner.model.targets import FrameTarget

if TYPE_CHECKING:
    from planner.nlp.program import Samples
    from robots import Robot

GOAL_TOLERANCE = 1e-6  # [m] or [rad]: largest error a certified plan may leave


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
