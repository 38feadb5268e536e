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

chained with the samples' dq/dx. Only the pairs the solver is given are evaluated
during the solve; the dense check evaluates every pair.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.constraints import PathConstraint
from planner.exceptions import InvalidInputError
from planner.nlp import Samples

if TYPE_CHECKING:
    from planner.obstacles import Obstacle
    from planner.problem import Problem
    from robots import Robot

FALLBACK_RADIUS_M = 0.05  # radius of the capsules put around links without collision geometry
SCREEN_DISTANCE_M = 0.10  # a pair joins the NLP once its distance is below clearance + this
DISTANCE_TOLERANCE_M = 1e-6  # violation of the clearance accepted on the dense grid [m]
GJK_TOLERANCE = 1e-9  # coal's GJK/EPA convergence tolerance; witness points good to about this


def fallback_capsules(robot: Robot, radius: float = FALLBACK_RADIUS_M) -> pin.GeometryModel:
    """Capsules of ``radius`` [m] between consecutive joint origins of the planned chain.

    Each moving joint gets one capsule per child joint (segment from its origin to
    the child's origin) or, for the last joints, one to its farthest attached frame
    (the end effector). Zero-length segments (coincident joint origins) are skipped.
    """
    import coal

    model = robot.model
    geom = pin.GeometryModel()
    z = np.array([0.0, 0.0, 1.0])
    for j in range(1, model.njoints):
        ends = [
            model.jointPlacements[c].translation for c in range(1, model.njoints) if model.parents[c] == j
        ]
        if not ends:
            frames = [f.placement.translation for f in model.frames if f.parentJoint == j]
            if frames:
                ends = [max(frames, key=np.linalg.norm)]
        for k, end in enumerate(ends):
            length = float(np.linalg.norm(end))
            if length < 1e-6:
                continue
            rotation = pin.Quaternion.FromTwoVectors(z, end / length).matrix()
            placement = pin.SE3(rotation, 0.5 * np.asarray(end))
            name = f"{model.names[j]}_capsule{k}"
            body = next((i for i, f in enumerate(model.frames) if f.parentJoint == j), 0)
            geom.addGeometryObject(pin.GeometryObject(name, j, body, placement, coal.Capsule(radius, length)))
    return geom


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


class DistanceConstraint(PathConstraint):
    """Every listed body pair keeps at least ``clearance`` [m] apart at every sample.

    Columns are the scene's pairs ``pairs`` (obstacle pairs or self-collision pairs);
    the margin is distance - clearance [m].
    """

    unit = "m"

    def __init__(
        self,
        name: str,
        scene: CollisionScene,
        pairs: np.ndarray,
        clearance: float,
        fixed_start: bool,
        fixed_end: bool,
        tolerance: float = DISTANCE_TOLERANCE_M,
    ) -> None:
        self.name, self.scene = name, scene
        self.pairs = np.asarray(pairs, dtype=int)
        self.clearance = float(clearance)
        self.fixed_start, self.fixed_end = fixed_start, fixed_end
        self.tolerance = tolerance

    @property
    def columns(self) -> int:
        """Number of body pairs."""
        return int(self.pairs.size)

    def margin_matrix(self, smp: Samples, solver: bool = False) -> np.ndarray:
        """distance - clearance (N, pairs) [m]."""
        q = smp.q[self._rows(smp, solver)]
        return self.scene.distances(q, self.pairs)[0] - self.clearance

    def margins(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """Solver rows: only the ``active`` (sample, pair) entries are evaluated."""
        q = smp.q[self._rows(smp, True)]
        dist, _ = self.scene.distances(q, self.pairs, derivatives=True, mask=active)
        m = dist - self.clearance
        return m.ravel() if active is None else m[active]

    def jacobian(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """d margins / dx (rows, nx): distance gradients chained with dq/dx."""
        rows = self._rows(smp, True)
        _, grad = self.scene.distances(smp.q[rows], self.pairs, derivatives=True, mask=active)
        if active is not None:
            j, p = np.nonzero(active)
            return np.einsum("kn,knx->kx", grad[j, p], smp.jacobian("q")[rows][j])
        jac = np.einsum("jpn,jnx->jpx", grad, smp.jacobian("q")[rows])
        return jac.reshape(-1, jac.shape[2])

    def screen(self, smp: Samples) -> np.ndarray:
        """(sample, pair) entries closer than clearance + SCREEN_DISTANCE_M on the solver rows."""
        return self.margin_matrix(smp, solver=True) < SCREEN_DISTANCE_M

    def column_label(self, column: int) -> str:
        """The two bodies of the pair."""
        return self.scene.pair_label(int(self.pairs[column]))

    def describe(self, smp: Samples) -> str:
        """E.g. 'obstacles: link forearm_link_0 and obstacle 0 (...) are 0.031 m inside the clearance'."""
        m = self.margin_matrix(smp)
        row, col = np.unravel_index(int(np.argmin(m)), m.shape)
        depth = -m[row, col]
        return (
            f"{self.name}: {self.column_label(int(col))} come {depth:.3g} m closer than the clearance "
            f"{self.clearance:g} m (t = {smp.t[row]:.3g} s)"
        )

    def severity(self, smp: Samples) -> float:
        """Violation relative to a 1 cm scale."""
        return -self.worst(smp) / 0.01


def distance_constraints(problem: Problem) -> list[DistanceConstraint]:
    """Obstacle and self-collision constraints of a Problem, sharing one CollisionScene.

    Raises InvalidInputError if an obstacle is within the clearance of geometry fixed
    to the world (the robot's base): no motion can fix that.
    """
    scene = CollisionScene(problem.robot, problem.obstacles, problem.self_collision)
    out: list[DistanceConstraint] = []
    fixed_end = not problem.free_final
    gm = scene.geometry_model
    fixed = [g for g in scene.robot_geometries if gm.geometryObjects[g].parentJoint == 0]
    if fixed and scene.obstacle_geometries:
        _check_fixed_geometry(scene, fixed, problem.clearance)
    _check_boundaries(scene, problem)
    if scene.n_obstacle_pairs:
        pairs = np.arange(scene.n_obstacle_pairs)
        out.append(DistanceConstraint("obstacles", scene, pairs, problem.clearance, True, fixed_end))
    if len(scene.pairs) > scene.n_obstacle_pairs:
        pairs = np.arange(scene.n_obstacle_pairs, len(scene.pairs))
        out.append(DistanceConstraint("self_collision", scene, pairs, problem.clearance, True, fixed_end))
    return out


def _check_boundaries(scene: CollisionScene, problem: Problem) -> None:
    """q0 (and a fixed qf) must already keep the clearance: no decision variable moves them."""
    ends = [("q0", problem.q0)] + ([] if problem.free_final else [("qf", problem.qf)])
    for what, q in ends:
        dist, _ = scene.distances(np.atleast_2d(q), np.arange(len(scene.pairs)))
        k = int(np.argmin(dist[0])) if dist.size else 0
        if dist.size and dist[0, k] < problem.clearance - DISTANCE_TOLERANCE_M:
            raise InvalidInputError(
                f"{what} puts {scene.pair_label(k)} {dist[0, k]:.3g} m apart, less than the clearance "
                f"{problem.clearance:g} m"
            )


def _check_fixed_geometry(scene: CollisionScene, fixed: list[int], clearance: float) -> None:
    import coal

    gm = scene.geometry_model
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    for g in fixed:
        obj = gm.geometryObjects[g]
        for k, o in enumerate(scene.obstacle_geometries):
            obs = gm.geometryObjects[o]
            res.clear()
            d = coal.distance(
                obj.geometry,
                coal.Transform3s(obj.placement.rotation, obj.placement.translation),
                obs.geometry,
                coal.Transform3s(obs.placement.rotation, obs.placement.translation),
                req,
                res,
            )
            if d < clearance:
                raise InvalidInputError(
                    f"obstacle {k} ({scene.obstacles[k].describe()}) is {d:.3g} m from the robot's fixed "
                    f"geometry {obj.name}, less than the clearance {clearance:g} m: no motion can avoid it"
                )
