"""Obstacles in the world frame: spheres, boxes and capsules, in [m] and [rad].

Each obstacle is a small frozen dataclass that validates itself, converts to and from
the shared JSON dict schema (``to_dict``/:func:`obstacle_from_dict`, also what
``result.extra["obstacles"]`` holds) and gives its coal shape and world placement for
the distance computations of :mod:`planner.collision`. :func:`parse_obstacle` reads
the command-line form ``sphere:x,y,z,r``, ``box:x,y,z,sx,sy,sz[,roll,pitch,yaw]``,
``capsule:ax,ay,az,bx,by,bz,r``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.exceptions import InvalidInputError

OBSTACLE_TYPES = ("sphere", "box", "capsule")
CLI_FORMS = "sphere:x,y,z,r | box:x,y,z,sx,sy,sz[,roll,pitch,yaw] | capsule:ax,ay,az,bx,by,bz,r"


def _point(value: object, what: str, size: int = 3) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be {size} numbers, got {value!r}") from None
    if arr.size != size or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be {size} finite numbers, got {np.ravel(value).tolist()}")
    return arr


class _Shape:
    """Equality and hashing by the JSON dict (the fields are numpy arrays)."""

    def to_dict(self) -> dict:  # pragma: no cover - every shape overrides it
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Shape) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(repr(self.to_dict()))


def _length(value: object, what: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number of metres > 0, got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise InvalidInputError(f"{what} must be a finite number of metres > 0, got {value!r}")
    return v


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

        return pin.SE3(pin.rpy.rpyToMatrix(*self.rpy), self.center)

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

    def placement(self):
        """World placement (pinocchio.SE3): midpoint, z axis along b - a."""
        import pinocchio as pin

        axis = self.b - self.a
        length = np.linalg.norm(axis)
        rotation = np.eye(3)
        if length > 0:
            rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / length).matrix()
        return pin.SE3(rotation, 0.5 * (self.a + self.b))

    def describe(self) -> str:
        """Short human-readable form for messages."""
        a, b = (", ".join(f"{v:g}" for v in p) for p in (self.a, self.b))
        return f"capsule r={self.radius:g} from ({a}) to ({b})"


Obstacle = Sphere | Box | Capsule


def obstacle_from_dict(doc: object) -> Obstacle:
    """An obstacle from the shared dict schema (see the module docstring)."""
    if isinstance(doc, _Shape):
        return doc
    if not isinstance(doc, dict) or doc.get("type") not in OBSTACLE_TYPES:
        raise InvalidInputError(
            f"an obstacle must be a dict with type one of {', '.join(OBSTACLE_TYPES)}, got {doc!r}"
        )
    kind = doc["type"]
    keys = {"sphere": ("center", "radius"), "box": ("center", "size"), "capsule": ("a", "b", "radius")}[kind]
    missing = [k for k in keys if k not in doc]
    if missing:
        raise InvalidInputError(f"{kind} obstacle lacks {', '.join(missing)}: {doc!r}")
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


def load_obstacles(path: str | Path) -> list[Obstacle]:
    """Obstacles from a JSON file: a list of obstacle dicts, or {"obstacles": [...]}.

    A trajectory file written by a plan with obstacles also qualifies: its
    ``extra.obstacles`` are read.
    """
    from planner.io import read_json

    doc = read_json(path, "obstacle file")
    if isinstance(doc, dict):
        doc = doc.get("obstacles", doc.get("extra", {}).get("obstacles"))
    if not isinstance(doc, list):
        raise InvalidInputError(
            f"obstacle file '{path}' must hold a list of obstacles or {{\"obstacles\": [...]}}"
        )
    return [obstacle_from_dict(o) for o in doc]
