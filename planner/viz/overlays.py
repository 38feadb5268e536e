"""What a result's ``extra`` adds to a picture: obstacles, a simulated motion, a tool frame.

The shared conventions (world frame, metres, radians, seconds):

    extra["obstacles"]  list of {"type": "sphere", "center": [x,y,z], "radius": r},
                        {"type": "box", "center": [x,y,z], "size": [sx,sy,sz], "rpy": [r,p,y]}
                        (full edge lengths) or {"type": "capsule", "a": [..], "b": [..], "radius": r}
    extra["simulated"]  {"label": str, "t": [N], "q": [[N x n]], "qd": [[N x n]]}, joints order
    extra["frame"]      name of the frame whose path is drawn (default: the model's last frame)

Drawing code (``planner.viz.replay``, ``planner.viz.plot``) reads them only through this module,
so a malformed entry fails in one place with one clear message. Obstacles are the one
obstacle model, :mod:`planner.model.obstacles`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError
from planner.model.obstacles import Box, Capsule, Obstacle, Sphere, obstacle_from_dict

__all__ = ["Box", "Capsule", "Obstacle", "Simulated", "Sphere", "obstacles", "simulated"]


def obstacles(extra: dict) -> list[Obstacle]:
    """The obstacles of ``extra`` (empty list when there are none)."""
    entries = extra.get("obstacles") or []
    if not isinstance(entries, list):
        raise InvalidInputError(f"extra.obstacles must be a list, got {type(entries).__name__}")
    return [obstacle_from_dict(e, f"extra.obstacles[{i}]") for i, e in enumerate(entries)]


@dataclass(frozen=True)
class Simulated:
    """A simulated (actual) motion: times ``t`` (N,) [s], positions ``q`` (N, n) [rad]."""

    label: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """Positions (M, n) [rad] at times t [s], linearly interpolated, held beyond the ends."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.stack([np.interp(t, self.t, self.q[:, i]) for i in range(self.q.shape[1])], axis=1)


def simulated(extra: dict, n: int) -> Simulated | None:
    """The simulated motion of ``extra`` for n joints, or None when there is none."""
    sim = extra.get("simulated")
    if sim is None:
        return None
    if not isinstance(sim, dict):
        raise InvalidInputError("extra.simulated must be a dict with 't' and 'q'")
    try:
        t = np.asarray(sim["t"], dtype=float).reshape(-1)
        q = np.asarray(sim["q"], dtype=float)
        qd = None if sim.get("qd") is None else np.asarray(sim["qd"], dtype=float)
    except KeyError as exc:
        raise InvalidInputError(f"extra.simulated lacks {exc}") from None
    except (TypeError, ValueError):
        raise InvalidInputError("extra.simulated fields t, q, qd must be numeric") from None
    if t.size < 2 or q.shape != (t.size, n) or (qd is not None and qd.shape != q.shape):
        raise InvalidInputError(
            f"extra.simulated needs t (N >= 2) and q, qd of shape (N, {n}); "
            f"got t {t.shape}, q {q.shape}" + ("" if qd is None else f", qd {qd.shape}")
        )
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise InvalidInputError("extra.simulated times t must be finite and increasing")
    return Simulated(str(sim.get("label", "simulated")), t, q, qd)


def end_effector_frame(model: pin.Model, extra: dict) -> int:
    """Id of the frame whose path is drawn: ``extra["frame"]`` or the model's last frame."""
    name = extra.get("frame")
    if name is None:
        return model.nframes - 1
    if not isinstance(name, str) or not model.existFrame(name):
        names = ", ".join(f.name for f in model.frames)
        raise InvalidInputError(f"extra.frame {name!r} is not a frame of the model; frames: {names}")
    return model.getFrameId(name)


def frame_positions(robot, frame: int, q: np.ndarray) -> np.ndarray:
    """World positions (N, 3) [m] of ``frame`` at joint positions q (N, n) [rad]."""
    model = robot.model
    data = model.createData()
    out = np.empty((len(q), 3))
    for j, config in enumerate(robot.configuration(q)):
        pin.framesForwardKinematics(model, data, config)
        out[j] = data.oMf[frame].translation
    return out


def chain_positions(robot, frame: int, q: np.ndarray) -> np.ndarray:
    """Joint origins from the base to ``frame``, then the frame: (N, m, 3) [m] at q (N, n)."""
    model = robot.model
    data = model.createData()
    chain = [j for j in model.supports[model.frames[frame].parentJoint] if j > 0]
    out = np.empty((len(q), len(chain) + 1, 3))
    for k, config in enumerate(robot.configuration(q)):
        pin.framesForwardKinematics(model, data, config)
        for m, j in enumerate(chain):
            out[k, m] = data.oMi[j].translation
        out[k, -1] = data.oMf[frame].translation
    return out
