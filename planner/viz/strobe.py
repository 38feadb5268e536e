"""Multiple-exposure drawings of the arm (the paper's Figure 4): planar in its plane, spatial in 3D.

Exposures every ``interval`` [s] (a spatial arm: SPATIAL_EXPOSURES instants by default),
link chains and end-effector paths in [m], obstacles from the plan's ``extra``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner._checks import seconds
from planner.exceptions import InvalidInputError
from planner.viz import overlays
from planner.viz.motion import Motion

if TYPE_CHECKING:
    from matplotlib.figure import Figure, SubFigure

    from robots import Robot

DEFAULT_INTERVAL_S = 0.1  # the paper's Figure 4 exposure interval [s]
SPATIAL_EXPOSURES = 6  # arms drawn in a 3D strobe when no interval is given
MAX_EXPOSURES = 400
PATH_SAMPLES = 201


def exposure_times(t0: float, tf: float, interval: float) -> np.ndarray:
    """t0, t0 + interval, ... up to tf, and tf itself [s]."""
    interval = seconds(interval, "interval")
    count = int(np.floor((tf - t0) / interval + 1e-9)) + 1
    if count > MAX_EXPOSURES:
        raise InvalidInputError(
            f"interval {interval} s gives {count} exposures over {tf - t0:.3g} s; at most {MAX_EXPOSURES}"
        )
    times = t0 + interval * np.arange(count)
    return times if tf - times[-1] < 1e-9 else np.append(times, tf)


def plane_basis(robot: Robot) -> tuple[np.ndarray, tuple[str, str]] | None:
    """Axes (2, 3) and their names spanning a planar arm's plane, or None if it is spatial.

    Planar: every revolute joint axis is parallel (then they stay parallel in every
    posture) and every prismatic axis lies in the plane they are normal to.
    """
    model = robot.model
    data = model.createData()
    jac = pin.computeJointJacobians(model, data, pin.neutral(model))  # world frame, 6 x nv
    revolute = [jac[3:, k] for k in range(model.nv) if np.linalg.norm(jac[3:, k]) > 1e-9]
    prismatic = [jac[:3, k] for k in range(model.nv) if np.linalg.norm(jac[3:, k]) <= 1e-9]
    if not revolute:
        return None
    normal = revolute[0] / np.linalg.norm(revolute[0])
    if any(np.linalg.norm(np.cross(normal, a / np.linalg.norm(a))) > 1e-6 for a in revolute):
        return None
    if any(abs(normal @ a) > 1e-6 * np.linalg.norm(a) for a in prismatic):
        return None
    eye = np.eye(3)
    for axis, (u, v), names in ((2, (0, 1), ("x", "y")), (1, (0, 2), ("x", "z")), (0, (1, 2), ("y", "z"))):
        if abs(abs(normal[axis]) - 1.0) < 1e-9:
            return np.stack([eye[u], eye[v]]), names
    seed = eye[int(np.argmin(np.abs(normal)))]
    u = seed - (seed @ normal) * normal
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)]), ("u", "v")


def _robot(motion: Motion, cache: dict) -> Robot:
    if motion.loaded is not None:
        return motion.loaded
    key = (motion.robot, motion.joints)
    if key not in cache:
        import robots

        cache[key] = robots.load(motion.robot, joints=list(motion.joints))
    return cache[key]


@dataclass(frozen=True)
class _Exposures:
    """What a strobe panel draws for one motion, in world coordinates [m]."""

    times: np.ndarray
    arms: np.ndarray  # (E, m, 3): joint origins then the end-effector frame, per exposure
    path: np.ndarray  # (P, 3) end-effector path
    actual: np.ndarray | None  # (P', 3) simulated end-effector path
    obstacles: list


def _exposures(motion: Motion, robot: Robot, times: np.ndarray) -> _Exposures:
    frame = overlays.end_effector_frame(robot.model, motion.extra)
    tr = motion.trajectory
    arms = overlays.chain_positions(robot, frame, tr(times))
    path = overlays.frame_positions(robot, frame, tr(np.linspace(tr.t0, tr.tf, PATH_SAMPLES)))
    sim = motion.simulated()
    actual = None
    if sim is not None:
        actual = overlays.frame_positions(
            robot, frame, sim.at(np.linspace(sim.t[0], sim.t[-1], PATH_SAMPLES))
        )
    return _Exposures(times, arms, path, actual, overlays.obstacles(motion.extra))


def _planar_panel(ax, ex: _Exposures, basis: np.ndarray, names: tuple[str, str], colour: str) -> None:
    from matplotlib.patches import Polygon
    from scipy.spatial import ConvexHull

    for ob in ex.obstacles:  # convex solids: the shadow is the hull of the projected surface
        flat = ob.mesh()[0] @ basis.T
        hull = flat[ConvexHull(flat).vertices]
        ax.add_patch(Polygon(hull, closed=True, fc="0.75", ec="0.45", lw=0.8, alpha=0.7))
    count = len(ex.times)
    for e, arm in enumerate(ex.arms @ basis.T):
        ends = e in (0, count - 1)
        shade = 0.35 + 0.65 * e / max(count - 1, 1)
        ax.plot(arm[:, 0], arm[:, 1], color=colour, alpha=shade, lw=2.2 if ends else 1.1, marker="o", ms=2.5)
    path = ex.path @ basis.T
    ax.plot(path[:, 0], path[:, 1], color="0.2", lw=0.8, ls="-", label="end-effector path")
    if ex.actual is not None:
        actual = ex.actual @ basis.T
        ax.plot(actual[:, 0], actual[:, 1], color="C3", lw=1.0, ls="--", label="actual path")
    base = ex.arms[0, 0] @ basis.T
    ax.plot(*base, marker="^", ms=10, color="k", ls="none")
    ax.set_xlabel(f"{names[0]} [m]")
    ax.set_ylabel(f"{names[1]} [m]")
    ax.grid(True, lw=0.3, alpha=0.6)


def _spatial_panel(ax, ex: _Exposures, colour: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    points = [ex.path, ex.arms.reshape(-1, 3)]
    for ob in ex.obstacles:
        vertices, faces = ob.mesh()
        ax.add_collection3d(Poly3DCollection(vertices[faces], fc="0.6", ec="none", alpha=0.35))
        points.append(vertices)
    count = len(ex.times)
    for e, arm in enumerate(ex.arms):
        shade = 0.35 + 0.65 * e / max(count - 1, 1)
        ax.plot(*arm.T, color=colour, alpha=shade, lw=2.0, marker="o", ms=2.5)
    ax.plot(*ex.path.T, color="0.2", lw=0.9, label="end-effector path")
    if ex.actual is not None:
        ax.plot(*ex.actual.T, color="C3", lw=1.0, ls="--", label="actual path")
        points.append(ex.actual)
    cloud = np.vstack([*points, np.zeros((1, 3))])
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 0.1)
    ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half))
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def draw_strobe(fig: Figure | SubFigure, motions: list[Motion], interval: float | None = None) -> None:
    """One multiple-exposure panel per motion; planar arms share their axis limits."""
    cache: dict = {}
    panels = []
    for c, m in enumerate(motions):
        robot = _robot(m, cache)
        basis = plane_basis(robot)
        tr = m.trajectory
        if interval is None and basis is None:
            times = np.linspace(tr.t0, tr.tf, SPATIAL_EXPOSURES)
            every = f"{SPATIAL_EXPOSURES} instants"
        else:
            step = DEFAULT_INTERVAL_S if interval is None else interval
            times, every = exposure_times(tr.t0, tr.tf, step), f"every {step:.3g} s"
        panels.append((m, basis, _exposures(m, robot, times), f"C{c % 10}", every))
    axes = []
    for i, (m, basis, ex, colour, every) in enumerate(panels):
        tag = f"({chr(ord('a') + i)}) " if len(panels) > 1 else ""
        title = f"{tag}{m.label}, {every}"
        if basis is None:
            ax = fig.add_subplot(1, len(panels), i + 1, projection="3d")
            _spatial_panel(ax, ex, colour)
        else:
            ax = fig.add_subplot(1, len(panels), i + 1)
            _planar_panel(ax, ex, basis[0], basis[1], colour)
            axes.append(ax)
        ax.set_title(title, fontsize="medium")
        ax.legend(fontsize="small", loc="best")
    if axes:  # the same scale in every planar panel, as in the paper's Figure 4
        lims = np.array([[*a.dataLim.intervalx, *a.dataLim.intervaly] for a in axes])
        lo, hi = lims[:, [0, 2]].min(axis=0), lims[:, [1, 3]].max(axis=0)
        half = 0.55 * float(np.max(hi - lo))
        centre = 0.5 * (lo + hi)
        for a in axes:
            a.set_xlim(centre[0] - half, centre[0] + half)
            a.set_ylim(centre[1] - half, centre[1] + half)
            a.set_aspect("equal", adjustable="box")
