"""Obstacles in the world frame: spheres, boxes and capsules, in [m] and [rad].

Each obstacle is a small frozen dataclass that validates itself, converts to and from
the shared JSON dict schema (``to_dict``/:func:`obstacle_from_dict`, also what
``result.extra["obstacles"]`` holds) and gives its coal shape and world placement for
the distance computations of :mod:`planner.geometry.scene`. :func:`parse_obstacle` reads
the command-line form ``sphere:x,y,z,r``, ``box:x,y,z,sx,sy,sz[,roll,pitch,yaw]``,
``capsule:ax,ay,az,bx,by,bz,r``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner._checks import metres as _length
from planner._checks import point as _point
from planner._files import read_json
from planner.exceptions import InvalidInputError
from planner.model.document import Document, shown

OBSTACLE_TYPES = ("sphere", "box", "capsule")
CLI_FORMS = "sphere:x,y,z,r | box:x,y,z,sx,sy,sz[,roll,pitch,yaw] | capsule:ax,ay,az,bx,by,bz,r"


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


class _Shape:
    """Equality and hashing by the JSON dict (the fields are numpy arrays)."""

    def to_dict(self) -> dict:  # pragma: no cover - every shape overrides it
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Shape) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(repr(self.to_dict()))


@dataclass(frozen=True, eq=False)
class Sphere(_Shape):
    """Ball of ``radius`` [m] about ``center`` [m]."""

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _point(self.center, "sphere center"))
        object.__setattr__(self, "radius", _length(self.radius, "sphere radius"))

    def to_dict(self) -> dict:
        """The shared schema: {"type": "sphere", "center": [x, y, z], "radius": r}."""
        return {"type": "sphere", "center": self.center.tolist(), "radius": self.radius}

    def shape(self):
        """The coal collision shape, in its own frame."""
        import coal

        return coal.Sphere(self.radius)

    def placement(self):
        """World placement (pinocchio.SE3) of the shape's frame."""
        import pinocchio as pin

        return pin.SE3(np.eye(3), self.center)

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: vertices (V, 3) [m], faces (F, 3)."""
        v, f = _sphere_mesh()
        return self.center + self.radius * v, f

    def describe(self) -> str:
        """Short human-readable form for messages."""
        return f"sphere r={self.radius:g} at ({', '.join(f'{v:g}' for v in self.center)})"


@dataclass(frozen=True, eq=False)
class Box(_Shape):
    """Box of full edge lengths ``size`` [m] centred at ``center`` [m], turned by ``rpy`` [rad]."""

    center: np.ndarray
    size: np.ndarray
    rpy: np.ndarray = (0.0, 0.0, 0.0)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _point(self.center, "box center"))
        size = _point(self.size, "box size")
        if np.any(size <= 0):
            raise InvalidInputError(f"box size must be 3 edge lengths > 0 [m], got {size.tolist()}")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "rpy", _point(self.rpy, "box rpy"))

    def to_dict(self) -> dict:
        """The shared schema: {"type": "box", "center", "size" (full edges), "rpy"}."""
        return {
            "type": "box",
            "center": self.center.tolist(),
            "size": self.size.tolist(),
            "rpy": self.rpy.tolist(),
        }

    def shape(self):
        """The coal collision shape (coal.Box takes full edge lengths)."""
        import coal

        return coal.Box(*self.size)

    def placement(self):
        """World placement (pinocchio.SE3): rotation from roll-pitch-yaw."""
        import pinocchio as pin

        return pin.SE3(self.rotation(), self.center)

    def rotation(self) -> np.ndarray:
        """The box's orientation (3, 3), from roll-pitch-yaw."""
        import pinocchio as pin

        return pin.rpy.rpyToMatrix(*self.rpy)

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: vertices (8, 3) [m], faces (12, 3)."""
        corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
        vertices = self.center + (corners * self.size) @ self.rotation().T
        faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1]]
        faces += [[2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
        return vertices, np.array(faces)

    def describe(self) -> str:
        """Short human-readable form for messages."""
        return f"box {'x'.join(f'{v:g}' for v in self.size)} at ({', '.join(f'{v:g}' for v in self.center)})"


@dataclass(frozen=True, eq=False)
class Capsule(_Shape):
    """Segment ``a``-``b`` [m] swept by a ball of ``radius`` [m]."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _point(self.a, "capsule end a"))
        object.__setattr__(self, "b", _point(self.b, "capsule end b"))
        object.__setattr__(self, "radius", _length(self.radius, "capsule radius"))

    def to_dict(self) -> dict:
        """The shared schema: {"type": "capsule", "a": [x,y,z], "b": [x,y,z], "radius": r}."""
        return {"type": "capsule", "a": self.a.tolist(), "b": self.b.tolist(), "radius": self.radius}

    def shape(self):
        """The coal capsule: axis z, total segment length |b - a|."""
        import coal

        return coal.Capsule(self.radius, float(np.linalg.norm(self.b - self.a)))

    @property
    def length(self) -> float:
        """Distance between the two end centres [m]."""
        return float(np.linalg.norm(self.b - self.a))

    def rotation(self) -> np.ndarray:
        """A rotation (3, 3) taking the z axis onto the direction a -> b."""
        import pinocchio as pin

        if self.length < 1e-12:
            return np.eye(3)
        axis = (self.b - self.a) / self.length
        return pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis).matrix()

    def placement(self):
        """World placement (pinocchio.SE3): midpoint, z axis along b - a."""
        import pinocchio as pin

        return pin.SE3(self.rotation(), 0.5 * (self.a + self.b))

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Surface triangles: two hemispherical caps joined by a cylinder."""
        v, f = _sphere_mesh()
        half = np.where(v[:, 2:] >= 0, 0.5, -0.5) * np.array([0.0, 0.0, self.length])
        local = self.radius * v + half  # the sphere split at its equator and pulled apart
        return 0.5 * (self.a + self.b) + local @ self.rotation().T, f

    def describe(self) -> str:
        """Short human-readable form for messages."""
        a, b = (", ".join(f"{v:g}" for v in p) for p in (self.a, self.b))
        return f"capsule r={self.radius:g} from ({a}) to ({b})"


Obstacle = Sphere | Box | Capsule


def obstacle_from_dict(doc: object, where: str = "obstacle") -> Obstacle:
    """An obstacle from the shared dict schema (see the module docstring); ``where`` names it in errors."""
    if isinstance(doc, _Shape):
        return doc
    if not isinstance(doc, dict):
        raise InvalidInputError(f"{where} must be a dict with a 'type', got {doc!r}")
    kind = doc.get("type")
    if kind not in OBSTACLE_TYPES:
        raise InvalidInputError(f"{where} has type {kind!r}; allowed: {', '.join(OBSTACLE_TYPES)}")
    keys = {"sphere": ("center", "radius"), "box": ("center", "size"), "capsule": ("a", "b", "radius")}[kind]
    missing = [k for k in keys if k not in doc]
    if missing:
        raise InvalidInputError(f"{where} ({kind}) lacks {', '.join(missing)}: {doc!r}")
    if kind == "sphere":
        return Sphere(doc["center"], doc["radius"])
    if kind == "box":
        return Box(doc["center"], doc["size"], doc.get("rpy", (0.0, 0.0, 0.0)))
    return Capsule(doc["a"], doc["b"], doc["radius"])


def parse_obstacle(spec: str) -> Obstacle:
    """An obstacle from its command-line form, e.g. ``sphere:0.4,0,0.3,0.1``."""
    kind, sep, rest = str(spec).partition(":")
    kind = kind.strip().lower()
    if not sep or kind not in OBSTACLE_TYPES:
        raise InvalidInputError(f"obstacle '{spec}' is not one of {CLI_FORMS}")
    try:
        v = [float(p) for p in rest.replace(" ", "").split(",") if p]
    except ValueError:
        raise InvalidInputError(f"obstacle '{spec}': values must be numbers ({CLI_FORMS})") from None
    counts = {"sphere": (4,), "box": (6, 9), "capsule": (7,)}[kind]
    if len(v) not in counts:
        raise InvalidInputError(
            f"obstacle '{spec}' has {len(v)} values; {kind} takes "
            f"{' or '.join(map(str, counts))} ({CLI_FORMS})"
        )
    if kind == "sphere":
        return Sphere(v[:3], v[3])
    if kind == "box":
        return Box(v[:3], v[3:6], v[6:9] if len(v) == 9 else (0.0, 0.0, 0.0))
    return Capsule(v[:3], v[3:6], v[6])


def read_obstacle(doc: Document) -> Obstacle:
    """An obstacle from a file's JSON object (the shared schema), every field checked."""
    allowed = f"one of {', '.join(OBSTACLE_TYPES)}"
    kind = doc.raw("type", allowed)
    if kind not in OBSTACLE_TYPES:
        raise doc.error("type", allowed, shown(kind))
    if kind == "sphere":
        return Sphere(doc.array("center", (3,), " [m]"), doc.number("radius", above=0.0, unit=" [m]"))
    if kind == "capsule":
        a, b = (doc.array(k, (3,), " [m]") for k in ("a", "b"))
        return Capsule(a, b, doc.number("radius", above=0.0, unit=" [m]"))
    center = doc.array("center", (3,), " [m]")
    size = doc.array("size", (3,), " (full edge lengths > 0) [m]")
    if np.any(size <= 0):
        raise doc.error("size", "3 edge lengths > 0 [m]", shown(size.tolist()))
    return Box(center, size, doc.array("rpy", (3,), " [rad]", default=[0.0, 0.0, 0.0]))


def load_obstacles(path: str | Path) -> list[Obstacle]:
    """Obstacles from a JSON file: a list of obstacle objects, or {"obstacles": [...]}.

    A trajectory file written by a plan with obstacles also qualifies: its
    ``extra.obstacles`` are read. Every entry is checked (:func:`read_obstacle`).
    """
    data = read_json(path, "obstacle file")
    allowed = 'a list of obstacles, {"obstacles": [...]} or a trajectory file with obstacles'
    if not isinstance(data, (list, dict)):
        raise InvalidInputError(f"obstacle file '{path}' must hold {allowed}, got {shown(data)}")
    doc = Document({"obstacles": data} if isinstance(data, list) else data, "obstacle file", path)
    if "obstacles" not in doc and "extra" in doc:
        doc = doc.section("extra")
    if "obstacles" not in doc:
        raise doc.invalid(f"it must hold {allowed}")
    return [read_obstacle(doc.entry("obstacles", k, o)) for k, o in enumerate(doc.items("obstacles"))]
