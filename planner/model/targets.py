"""End-effector goals and via points: what to reach (the equality constraints are in planner.nlp).

A :class:`FrameTarget` names a frame of the URDF and a position [m] (optionally a
rotation): as ``Problem.goal`` it replaces the joint-space final state, whose final
configuration becomes free (paper eq. 3). A :class:`ViaPoint` is a joint
configuration or a frame target to pass at a given time [s]. The equality constraints
that reach them are :mod:`planner.nlp.equalities`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from planner._checks import real
from planner.exceptions import InvalidInputError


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
        object.__setattr__(self, "time", real(self.time, "via point time", noun="number of seconds"))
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
