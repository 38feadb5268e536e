"""Distances between the robot's collision geometry and obstacles (or itself), with exact gradients.

The robot is represented by its URDF collision geometry (``robot.collision_model``),
each mesh replaced by its convex hull (coal/qhull): the hull contains the mesh, so a
hull that keeps a clearance from an obstacle proves the mesh does too, and convex
shapes give coal a signed distance that is smooth enough for a gradient method
(penetration depth inside, not the distance to a mesh's surface). Primitive shapes
(boxes, cylinders, spheres, capsules) are used as they are. A robot without collision
geometry gets capsules around its links instead (see :func:`fallback_capsules`),
with a warning and a note in the result.

The obstacles join the robot's geometries in one ``pinocchio.GeometryModel`` as
objects fixed to the world, with a collision pair per (robot geometry, obstacle) and
per requested self-collision pair; ``pinocchio.computeDistance`` gives the signed
distance d, the witness points p1, p2 and the normal n (from the first body to the
second). Moving the witness point p1 of body 1 with velocity v1 changes d by -n.v1;
with the joint Jacobians J (world frame, ``pinocchio.computeJointJacobians``) of the
bodies' parent joints,

    dd/dq = -(n^T J_v1 + (p1 x n)^T J_w1) + (n^T J_v2 + (p2 x n)^T J_w2),

chained with the samples' dq/dx by :mod:`planner.nlp.distances`.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError
from planner.geometry.capsules import FALLBACK_RADIUS_M, fallback_capsules

if TYPE_CHECKING:
    from planner.model.obstacles import Obstacle
    from robots import Robot

GJK_TOLERANCE = 1e-9  # coal's GJK/EPA convergence tolerance; witness points good to about this


def _convex(geometry):
    """The convex hull of a mesh (coal BVH), or the shape itself if it is already convex."""
    import coal

    if isinstance(geometry, coal.BVHModelBase):
        vertices = coal.StdVec_Vec3s()
        vertices.extend(list(np.asarray(geometry.vertices())))
        return coal.Convex.convexHull(vertices, False, "Qt")
    return geometry


def robot_geometry(robot: Robot) -> tuple[pin.GeometryModel, str]:
    """The robot's collision geometry for planning, and where it comes from (for the result).

    Returns a new GeometryModel (the robot's own is not modified): meshes as convex
    hulls, primitives as they are; or fallback capsules, with a warning, when the
    robot has no collision geometry.
    """
    source = robot.collision_model
    if source is None or source.ngeoms == 0:
        warnings.warn(
            f"robot '{robot.name}' has no collision geometry: using capsules of radius "
            f"{FALLBACK_RADIUS_M} m between its joint origins for obstacle distances",
            UserWarning,
            stacklevel=3,
        )
        return fallback_capsules(robot), f"fallback capsules (radius {FALLBACK_RADIUS_M} m)"
    geom = pin.GeometryModel()
    for obj in source.geometryObjects:
        geom.addGeometryObject(
            pin.GeometryObject(
                obj.name, obj.parentJoint, obj.parentFrame, obj.placement, _convex(obj.geometry)
            )
        )
    return geom, "URDF collision geometry (meshes as convex hulls)"


class CollisionScene:
    """Robot geometry plus world-fixed obstacles in one GeometryModel, with distance pairs.

    ``pairs`` lists (first, second) geometry indices; obstacle pairs come first, then
    self-collision pairs. Owns one pinocchio Data and GeometryData, reused for every
    evaluation; the last evaluation is cached (margins and Jacobian share it).
    """

    def __init__(
        self,
        robot: Robot,
        obstacles: tuple[Obstacle, ...] = (),
        self_pairs: tuple[tuple[str, str], ...] = (),
    ) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.geometry_model, self.geometry_source = robot_geometry(robot)
        gm = self.geometry_model
        self.robot_geometries = list(range(gm.ngeoms))
        moving = [g for g in self.robot_geometries if gm.geometryObjects[g].parentJoint != 0]
        self.obstacles = tuple(obstacles)
        self.obstacle_geometries = []
        for k, obstacle in enumerate(self.obstacles):
            obj = pin.GeometryObject(f"obstacle_{k}", 0, 0, obstacle.placement(), obstacle.shape())
            self.obstacle_geometries.append(gm.addGeometryObject(obj))
        self.pairs: list[tuple[int, int]] = []
        for o in self.obstacle_geometries:
            for g in moving:
                self.pairs.append((g, o))
        self.n_obstacle_pairs = len(self.pairs)
        for a, b in self_pairs:
            for ga in self._geometries_of(a):
                for gb in self._geometries_of(b):
                    ja, jb = gm.geometryObjects[ga].parentJoint, gm.geometryObjects[gb].parentJoint
                    if ja == jb:
                        raise InvalidInputError(
                            f"self-collision pair ({a}, {b}): both move with joint "
                            f"'{self.model.names[ja]}', so their distance cannot change"
                        )
                    self.pairs.append((ga, gb))
        for first, second in self.pairs:
            gm.addCollisionPair(pin.CollisionPair(first, second))
        self.geometry_data = gm.createData()
        for req in self.geometry_data.distanceRequests:
            req.gjk_tolerance = GJK_TOLERANCE
            req.epa_tolerance = GJK_TOLERANCE
        # supports[g]: which planned joints move geometry g (0/1 per velocity index).
        self.supports = np.zeros((gm.ngeoms, self.model.nv))
        for g, obj in enumerate(gm.geometryObjects):
            for jid in self.model.supports[obj.parentJoint]:
                if jid > 0:
                    joint = self.model.joints[jid]
                    self.supports[g, joint.idx_v : joint.idx_v + joint.nv] = 1.0
        self._cache: tuple[bytes, bytes, bool, tuple] | None = None

    def _geometries_of(self, name: str) -> list[int]:
        """Geometry indices of a link (by link or geometry name)."""
        gm, model = self.geometry_model, self.model
        found = [
            g
            for g, obj in enumerate(gm.geometryObjects)
            if obj.name == name or model.frames[obj.parentFrame].name == name
        ]
        if not found:
            links = sorted({model.frames[obj.parentFrame].name for obj in gm.geometryObjects})
            raise InvalidInputError(
                f"self-collision link '{name}' has no collision geometry; "
                f"links with geometry: {', '.join(links)}"
            )
        return found

    def pair_label(self, pair: int) -> str:
        """Names of the two bodies of pair ``pair``, for messages."""
        first, second = self.pairs[pair]
        objs = self.geometry_model.geometryObjects
        if pair < self.n_obstacle_pairs:
            k = self.obstacle_geometries.index(second)
            return f"link {objs[first].name} and obstacle {k} ({self.obstacles[k].describe()})"
        return f"links {objs[first].name} and {objs[second].name}"

    def distances(
        self, q: np.ndarray, pairs: np.ndarray, derivatives: bool = False, mask: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Signed distances (N, P) [m] of the pair indices ``pairs`` at joint values q (N, n).

        With ``derivatives`` also dd/dq (N, P, n) [m/rad]. With ``mask`` (N, P) only
        those entries are computed (the others are nan, their gradients 0), and
        samples without any entry skip forward kinematics.
        """
        pairs = np.asarray(pairs, dtype=int)
        mask = np.ones((q.shape[0], pairs.size), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        key = (q.tobytes(), pairs.tobytes() + np.packbits(mask).tobytes(), derivatives)
        if self._cache is not None and self._cache[:3] == key:
            return self._cache[3]
        model, data = self.model, self.data
        gm, gd = self.geometry_model, self.geometry_data
        config = self.robot.configuration(q)
        N, P, n = q.shape[0], pairs.size, self.model.nv
        dist = np.full((N, P), np.nan)
        firsts = np.array([self.pairs[k][0] for k in pairs], dtype=int)
        seconds = np.array([self.pairs[k][1] for k in pairs], dtype=int)
        moving_second = self.supports[seconds].any(axis=1)  # self-collision pairs
        if derivatives:
            normals, p1, p2 = np.zeros((N, P, 3)), np.zeros((N, P, 3)), np.zeros((N, P, 3))
            jac = np.empty((N, 6, n))
        for j in range(N):
            wanted = np.flatnonzero(mask[j])
            if wanted.size == 0:
                if derivatives:
                    jac[j] = 0.0
                continue
            if derivatives:
                pin.computeJointJacobians(model, data, config[j])
                jac[j] = data.J  # world-frame joint Jacobians (6, nv), every joint's column
            else:
                pin.forwardKinematics(model, data, config[j])
            pin.updateGeometryPlacements(model, data, gm, gd)
            for c in wanted:
                res = pin.computeDistance(gm, gd, int(pairs[c]))
                dist[j, c] = res.min_distance
                if derivatives:
                    normals[j, c] = res.normal
                    p1[j, c] = res.getNearestPoint1()
                    if moving_second[c]:
                        p2[j, c] = res.getNearestPoint2()
        grad = None
        if derivatives:
            # Velocity of a point p of a body: v + w x p, so n.v(p) = n.v + (p x n).w.
            lin, ang = jac[:, :3], jac[:, 3:]
            g1 = np.einsum("jpk,jkn->jpn", normals, lin) + np.einsum(
                "jpk,jkn->jpn", np.cross(p1, normals), ang
            )
            g2 = np.einsum("jpk,jkn->jpn", normals, lin) + np.einsum(
                "jpk,jkn->jpn", np.cross(p2, normals), ang
            )
            grad = -g1 * self.supports[firsts][None] + g2 * self.supports[seconds][None]
        out = (dist, grad)
        self._cache = (*key, out)
        return out
