"""Frame kinematics on the planned joints: placements, Jacobians, inverse kinematics.

Joint values are the planner's angles (n,) [rad] ([m] for prismatic joints); the
Pinocchio configuration is obtained through ``robot.configuration`` so continuous
joints work too. Jacobians are with respect to those angles (Pinocchio's tangent).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot

IK_TOLERANCE = 1e-10  # [m] and [rad]: the CLIK loop stops below this error
IK_RESTARTS = 8
IK_PERTURBATION = 0.5  # [rad] standard deviation of the seeded restarts


def frame_id(robot: Robot, frame: str) -> int:
    """Index of a frame of the robot's reduced model (see :meth:`robots.Robot.frame_id`)."""
    return robot.frame_id(frame)


def frame_pose(robot: Robot, data: pin.Data, q: np.ndarray, fid: int) -> pin.SE3:
    """World placement of frame ``fid`` at joint values q (n,)."""
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q)[0])
    return data.oMf[fid].copy()


def frame_pose_jacobian(
    robot: Robot, data: pin.Data, q: np.ndarray, fid: int
) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
    """Placement of frame ``fid`` at q, its world-aligned linear Jacobian (3, n) and local angular one.

    The linear part maps joint rates to the frame origin's velocity in world axes
    [m/rad]; the angular part maps them to its angular velocity in the frame's own
    axes [rad/rad], the one that composes with ``pinocchio.Jlog3``.
    """
    model = robot.model
    pin.computeJointJacobians(model, data, robot.configuration(q)[0])
    pin.updateFramePlacement(model, data, fid)
    linear = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    angular = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[3:]
    return data.oMf[fid].copy(), linear, angular


def pose_error(pose: pin.SE3, position: np.ndarray, rotation: np.ndarray | None) -> np.ndarray:
    """Residual of a placement against a target: position error [m] (3), then log3 error [rad] (3).

    The orientation part is log3(R_target^T R), zero exactly at the target; it is left
    out when ``rotation`` is None (position-only target).
    """
    err = pose.translation - position
    if rotation is None:
        return err
    return np.concatenate([err, pin.log3(rotation.T @ pose.rotation)])


@dataclass(frozen=True)
class IKResult:
    """Inverse kinematics outcome: joint values, whether the target was reached, residual errors."""

    q: np.ndarray
    converged: bool
    position_error: float  # [m]
    orientation_error: float  # [rad], 0 for a position-only target
    iterations: int


def _clip(robot: Robot, q: np.ndarray) -> np.ndarray:
    return np.clip(q, robot.lower, robot.upper)


def _clik(
    robot: Robot,
    data: pin.Data,
    fid: int,
    position: np.ndarray,
    rotation: np.ndarray | None,
    seed: np.ndarray,
    *,
    max_iter: int,
    damping: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Damped least-squares CLIK from ``seed`` [rad], clipped to the position limits; target in [m]."""
    q = _clip(robot, seed.copy())
    err = np.full(3, np.inf)
    for it in range(max_iter):
        pose, lin, ang = frame_pose_jacobian(robot, data, q, fid)
        err = pose_error(pose, position, rotation)
        if np.abs(err).max() < IK_TOLERANCE:
            return q, err, it
        J = lin if rotation is None else np.vstack([lin, pin.Jlog3(rotation.T @ pose.rotation) @ ang])
        lam = damping * (1.0 + err @ err)  # more damping far away, Gauss-Newton at the end
        step = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(J.shape[0]), err)
        scale = min(1.0, 0.5 / max(np.abs(step).max(), 1e-12))  # at most 0.5 rad a step
        q = _clip(robot, q - scale * step)
    pose = frame_pose(robot, data, q, fid)
    return q, pose_error(pose, position, rotation), max_iter


def inverse_kinematics(
    robot: Robot,
    frame: str,
    position: np.ndarray,
    rotation: np.ndarray | None = None,
    seed: np.ndarray | None = None,
    *,
    restarts: int = IK_RESTARTS,
    max_iter: int = 200,
    damping: float = 1e-6,
    rng_seed: int = 0,
) -> IKResult:
    """Joint values placing ``frame`` at ``position`` [m] (and ``rotation``, 3x3) within limits.

    Damped least squares (CLIK) on position error and log3 orientation error from
    ``seed`` (default the middle of the limits, or 0); if that does not converge,
    ``restarts`` more tries from seeded random perturbations of the seed, growing in
    size. The first converged try wins (the seed itself first), so the answer is
    reproducible and near the seed posture; otherwise the try with the smallest
    error is returned with ``converged=False``.
    """
    fid = frame_id(robot, frame)
    data = robot.model.createData()
    position = np.asarray(position, dtype=float)
    base = np.zeros(robot.n) if seed is None else np.asarray(seed, dtype=float)
    rng = np.random.default_rng(rng_seed)
    best: tuple[float, np.ndarray, np.ndarray, int] | None = None
    for attempt in range(restarts + 1):
        start = base if attempt == 0 else base + IK_PERTURBATION * attempt**0.5 * rng.normal(size=robot.n)
        q, err, it = _clik(robot, data, fid, position, rotation, start, max_iter=max_iter, damping=damping)
        size = float(np.abs(err).max())
        if size < IK_TOLERANCE * 10:
            return IKResult(q, True, float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:])), it)
        if best is None or size < best[0]:
            best = (size, q, err, it)
    _, q, err, it = best
    return IKResult(q, False, float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:])), it)
