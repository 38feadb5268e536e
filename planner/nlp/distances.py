"""Obstacle and self-collision distances as path constraints: margin = distance - clearance [m].

Only the pairs the solver is given are evaluated during the solve; the dense check
evaluates every pair (see :mod:`planner.geometry.scene` for the distances and their
gradients with respect to q; here they are chained with the samples' dq/dx).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planner.exceptions import InvalidInputError
from planner.geometry.scene import CollisionScene
from planner.nlp.path import PathConstraint
from planner.nlp.program import Samples

if TYPE_CHECKING:
    from planner.model.problem import Problem

SCREEN_DISTANCE_M = 0.10  # a pair joins the NLP once its distance is below clearance + this
DISTANCE_TOLERANCE_M = 1e-5  # violation of the clearance accepted on the check grid [m] (10 um)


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
        m = dist - self.clearance - self.solver_backoff(smp)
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
