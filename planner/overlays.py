"""What a result's ``extra`` adds to a picture: obstacles, a simulated motion, a tool frame.

The shared conventions (world frame, metres, radians, seconds):

    extra["obstacles"]  list of {"type": "sphere", "center": [x,y,z], "radius": r},
                        {"type": "box", "center": [x,y,z], "size": [sx,sy,sz], "rpy": [r,p,y]}
                        (full edge lengths) or {"type": "capsule", "a": [..], "b": [..], "radius": r}
    extra["simulated"]  {"label": str, "t": [N], "q": [[N x n]], "qd": [[N x n]]}, joints order
    extra["frame"]      name of the frame whose path is drawn (default: the model's last frame)

Drawing code (``planner.replay``, ``planner.plot``) reads them only through this module,
so a malformed entry fails in one place with one clear message.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError

OBSTACLE_TYPES = ("sphere", "box", "capsule")


def _point(entry: dict, key: str, where: str, size: int = 3) -> np.ndarray:
    try:
        value = np.asarray(entry[key], dtype=float).reshape(-1)
    except KeyError:
        raise InvalidInputError(f"{where} lacks '{key}'") from None
    except (TypeError, ValueError):
        raise InvalidInputError(f"{where} field '{key}' must be {size} numbers") from None
    if value.shape != (size,) or not np.all(np.isfinite(value)):
        raise InvalidInputError(f"{where} field '{key}' must be {size} finite numbers, got {entry[key]!r}")
    return value


def _length(entry: dict, key: str, where: str) -> float:
    try:
        value = float(entry[key])
    except KeyError:
        raise InvalidInputError(f"{where} lacks '{key}'") from None
    except (TypeError, ValueError):
        raise InvalidInputError(f"{where} field '{key}' must be a number of metres") from None
    if not (np.isfinite(value) and value > 0):
        raise InvalidInputError(f"{where} field '{key}' must be a length > 0 [m], got {value!r}")
    return value


def _sphere_mesh(resolution: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere as a triangle mesh: vertices (V, 3), faces (F, 3)."""
    theta = np.linspace(0.0, np.pi, resolution + 1)[1:-1]  # poles added separately
    phi = np.linspace(0.0, 2 * np.pi, 2 * resolution, endpoint=False)
    rings = np.stack(
        [
            np.outer(np.sin(theta), np.cos(phi)),
            np.outer(np.sin(theta), np.sin(phi)),
            np.outer(np.cos(theta), np.ones_like(phi)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.vstack([[0.0, 0.0, 1.0], rings, [0.0, 0.0, -1.0]])
    m, r = phi.size, theta.size
    faces = []
    for j in range(m):
        faces.append([0, 1 + j, 1 + (j + 1) % m])
        faces.append([len(vertices) - 1, 1 + (r - 1) * m + (j + 1) % m, 1 + (r - 1) * m + j])
    for i in range(r - 1):
        for j in range(m):
            a, b = 1 + i * m + j, 1 + i * m + (j + 1) % m
            faces.append([a, a + m, b])
            faces.append([b, a + m, b + m])
    return vertices, np.array(faces)


@dataclass(frozen=True)
class Sphere:
    """A ball of ``radius`` [m] around ``center`` [m]."""

    center: np.ndarray
    radius: float

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: vertices (V, 3) [m], faces (F, 3)."""
        v, f = _sphere_mesh()
        return self.center + self.radius * v, f


@dataclass(frozen=True)
class Box:
    """A box of full edge lengths ``size`` [m], centred at ``center``, turned by ``rotation``."""

    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: vertices (8, 3) [m], faces (12, 3)."""
        corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
        vertices = self.center + (corners * self.size) @ self.rotation.T
        faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1]]
        faces += [[2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        return vertices, np.array(faces)


@dataclass(frozen=True)
class Capsule:
    """The segment ``a``-``b`` [m] swept by a ball of ``radius`` [m]."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """Distance between the two end centres [m]."""
        return float(np.linalg.norm(self.b - self.a))

    def rotation(self) -> np.ndarray:
        """A rotation (3, 3) taking the z axis onto the direction a -> b."""
        axis = self.b - self.a
        if self.length < 1e-12:
            return np.eye(3)
        return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / self.length).matrix()

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: two hemispherical caps joined by a cylinder."""
        v, f = _sphere_mesh()
        half = np.where(v[:, 2:] >= 0, 0.5, -0.5) * np.array([0.0, 0.0, self.length])
        local = self.radius * v + half  # the sphere split at its equator and pulled apart
        centre = 0.5 * (self.a + self.b)
        return centre + local @ self.rotation().T, f


Obstacle = Sphere | Box | Capsule


def parse_obstacle(entry: object, index: int = 0) -> Obstacle:
    """One obstacle from its dict (the shared convention in the module docstring)."""
    where = f"extra.obstacles[{index}]"
    if not isinstance(entry, dict):
        raise InvalidInputError(f"{where} must be a dict with a 'type', got {entry!r}")
    kind = entry.get("type")
    if kind == "sphere":
        return Sphere(_point(entry, "center", where), _length(entry, "radius", where))
    if kind == "box":
        size = _point(entry, "size", where)
        if np.any(size <= 0):
            raise InvalidInputError(
                f"{where} field 'size' must be three lengths > 0 [m], got {size.tolist()}"
            )
        rpy = _point(entry, "rpy", where) if "rpy" in entry else np.zeros(3)
        return Box(_point(entry, "center", where), size, pin.rpy.rpyToMatrix(*rpy))
    if kind == "capsule":
        return Capsule(_point(entry, "a", where), _point(entry, "b", where), _length(entry, "radius", where))
    raise InvalidInputError(f"{where} has type {kind!r}; allowed: {', '.join(OBSTACLE_TYPES)}")


def obstacles(extra: dict) -> list[Obstacle]:
    """The obstacles of ``extra`` (empty list when there are none)."""
    entries = extra.get("obstacles") or []
    if not isinstance(entries, list):
        raise InvalidInputError(f"extra.obstacles must be a list, got {type(entries).__name__}")
    return [parse_obstacle(e, i) for i, e in enumerate(entries)]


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
