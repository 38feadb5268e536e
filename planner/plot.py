"""Figures of plans with matplotlib (Agg, no screen, no pyplot state): the paper's plots.

Kinds (:func:`figure`):

    position  joint displacements over time, one panel per joint, several plans overlaid,
              boundary values marked (the paper's Figures 2 and 5)
    velocity  joint velocities, the same way
    torque    joint torques [N m]
    effort    the cost integrand sum_i tau_i^2 [N^2 m^2] over time, each plan's integral J
              in its legend entry (Figures 3 and 6)
    history   position, velocity and torque side by side per joint, the effort below
    strobe    multiple-exposure drawing of the arm at fixed time intervals (Figure 4): a
              planar arm (all joint axes parallel) in its plane, one panel per plan; a
              spatial arm in 3D with its end-effector path and the arm at a few instants
    all       history above strobe

A plan whose ``extra`` has a simulated motion gets it overlaid dashed (planned vs actual,
the paper's Figures 8 and 10), and its obstacles are drawn in the strobe panels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner import overlays
from planner.basis import Trajectory
from planner.exceptions import InvalidInputError

if TYPE_CHECKING:  # matplotlib and robots load only when a figure is drawn
    from matplotlib.figure import Figure, SubFigure

    from planner.result import Result
    from robots import Robot

KINDS = ("history", "position", "velocity", "torque", "effort", "strobe", "all")
FORMATS = ("png", "pdf", "svg")
UNITS = ("deg", "rad")
DEFAULT_INTERVAL_S = 0.1  # the paper's Figure 4 exposure interval [s]
SPATIAL_EXPOSURES = 6  # arms drawn in a 3D strobe when no interval is given
MAX_EXPOSURES = 400
PATH_SAMPLES = 201
DPI = 110
HISTORY_QUANTITIES = ("position", "velocity", "torque")


@dataclass(frozen=True)
class Motion:
    """One plan as plotted: samples of the closed-form trajectory and its torques.

    ``t`` (N,) [s]; ``q`` [rad], ``qd`` [rad/s], ``tau`` [N m] are (N, n) in ``joints``
    order. ``extra`` carries the overlays (:mod:`planner.overlays`).
    """

    label: str
    robot: str
    joints: tuple[str, ...]
    trajectory: Trajectory
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    extra: dict = field(default_factory=dict)
    loaded: Robot | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_result(cls, result: Result, label: str) -> Motion:
        """A Result's own samples and closed form."""
        return cls(
            label,
            result.robot,
            tuple(result.joints),
            result.trajectory,
            np.asarray(result.t, dtype=float),
            np.asarray(result.q, dtype=float),
            np.asarray(result.qd, dtype=float),
            np.asarray(result.tau, dtype=float),
            dict(result.extra or {}),
        )

    @classmethod
    def from_trajectory(
        cls, robot: Robot, trajectory: Trajectory, label: str, samples: int = 101, extra: dict | None = None
    ) -> Motion:
        """Any closed-form trajectory (e.g. the cubic guess), torques by inverse dynamics."""
        from planner.dynamics import inverse_dynamics

        t = np.linspace(trajectory.t0, trajectory.tf, samples)
        q, qd, qdd = (trajectory(t, m) for m in range(3))
        tau = inverse_dynamics(robot, robot.model.createData(), q, qd, qdd)
        spec = robot.source or robot.name
        return cls(label, spec, tuple(robot.joints), trajectory, t, q, qd, tau, dict(extra or {}), robot)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def simulated(self) -> overlays.Simulated | None:
        """The simulated (actual) motion in ``extra``, if any."""
        return overlays.simulated(self.extra, self.n)

    def effort(self) -> float:
        """Integral of sum_i tau_i^2 over the samples (Simpson) [N^2 m^2 s]."""
        from scipy.integrate import simpson

        return float(simpson(np.sum(self.tau**2, axis=1), x=self.t))


def as_motions(items: Sequence[Result | Motion], labels: Sequence[str] | None = None) -> list[Motion]:
    """Motions from Results or Motions, relabelled by ``labels`` if given."""
    if labels is not None and len(labels) != len(items):
        raise InvalidInputError(
            f"{len(labels)} label(s) for {len(items)} trajectories; give one label per file"
        )
    if not items:
        raise InvalidInputError("nothing to plot: give at least one trajectory")
    out = []
    for i, item in enumerate(items):
        label = labels[i] if labels is not None else getattr(item, "label", None) or f"plan {i + 1}"
        if isinstance(item, Motion):
            out.append(item if label == item.label else _relabel(item, label))
        else:
            out.append(Motion.from_result(item, label))
    return out


def _relabel(motion: Motion, label: str) -> Motion:
    from dataclasses import replace

    return replace(motion, label=label)


# -- time histories ----------------------------------------------------------------------


def _scale(quantity: str, units: str) -> float:
    return 180.0 / np.pi if units == "deg" and quantity != "torque" else 1.0


def _axis_label(quantity: str, joint: str, units: str) -> str:
    unit = {"position": units, "velocity": f"{units}/s", "torque": "N m"}[quantity]
    return f"{joint}\n{quantity} [{unit}]"


def _history_panel(ax, motions: list[Motion], quantity: str, joint: int, units: str) -> None:
    k = _scale(quantity, units)
    marked: set[tuple[float, float]] = set()
    for c, m in enumerate(motions):
        colour = f"C{c % 10}"
        values = {"position": m.q, "velocity": m.qd, "torque": m.tau}[quantity][:, joint]
        ax.plot(m.t, k * values, color=colour, lw=1.6, label=m.label)
        sim = m.simulated()
        if sim is not None and quantity != "torque":
            actual = sim.q if quantity == "position" else sim.qd
            if actual is not None:
                ax.plot(
                    sim.t,
                    k * actual[:, joint],
                    color=colour,
                    lw=1.2,
                    ls="--",
                    label=f"{m.label} ({sim.label})",
                )
        tr = m.trajectory
        ends = {"position": (tr.q0, tr.qf), "velocity": (tr.qd0, tr.qdf)}.get(quantity)
        if ends is None:
            continue
        start, end = k * ends[0][joint], k * ends[1][joint]
        ax.plot([tr.t0, tr.tf], [start, end], ls="none", marker="o", ms=4, color=colour)
        key = (round(float(start), 9), round(float(end), 9))
        if key not in marked:  # the boundary values bound a state-constrained plan
            marked.add(key)
            label = "boundary values" if len(marked) == 1 else None
            for value in sorted(set(key)):
                ax.axhline(value, color="0.55", lw=0.8, ls=":", label=label)
                label = None
    ax.grid(True, lw=0.3, alpha=0.6)


def _effort_panel(ax, motions: list[Motion]) -> None:
    for c, m in enumerate(motions):
        integrand = np.sum(m.tau**2, axis=1)
        ax.plot(m.t, integrand, color=f"C{c % 10}", lw=1.6, label=f"{m.label}: J = {m.effort():.4g} N² m² s")
    ax.set_ylabel("Σ τ² [N² m²]")
    ax.set_xlabel("time [s]")
    ax.set_ylim(bottom=0)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize="small", loc="best")


def _check_joints(motions: list[Motion]) -> int:
    n = motions[0].n
    for m in motions[1:]:
        if m.n != n:
            raise InvalidInputError(
                f"'{m.label}' has {m.n} joints and '{motions[0].label}' {n}: "
                "overlaid histories need the same joints"
            )
    return n


def draw_history(
    fig: Figure | SubFigure,
    motions: list[Motion],
    quantities: Sequence[str] = HISTORY_QUANTITIES,
    effort: bool = True,
    units: str = "deg",
) -> None:
    """Joint histories (one row per joint, one column per quantity), effort row below."""
    n = _check_joints(motions) if quantities else 0
    rows, cols = n + int(effort), max(len(quantities), 1)
    grid = fig.add_gridspec(rows, cols)
    first = None
    for col, quantity in enumerate(quantities):
        for j in range(n):
            ax = fig.add_subplot(grid[j, col], sharex=first)
            first = first or ax
            _history_panel(ax, motions, quantity, j, units)
            ax.set_ylabel(_axis_label(quantity, motions[0].joints[j], units), fontsize="small")
            if j == 0 and len(quantities) > 1:
                ax.set_title(quantity)
            if j == n - 1 and not effort:
                ax.set_xlabel("time [s]")
    if quantities:  # one legend for all panels, above them
        handles, names = fig.axes[0].get_legend_handles_labels() if fig.axes else ([], [])
        fig.legend(handles, names, loc="outside lower center", ncol=min(len(names), 4), fontsize="small")
    if effort:
        ax = fig.add_subplot(grid[n, :], sharex=first)
        _effort_panel(ax, motions)


# -- multiple-exposure drawings --------------------------------------------------------------


def exposure_times(t0: float, tf: float, interval: float) -> np.ndarray:
    """t0, t0 + interval, ... up to tf, and tf itself [s]."""
    if not (np.isfinite(interval) and interval > 0):
        raise InvalidInputError(f"interval must be a number of seconds > 0, got {interval!r}")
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


# -- figures and files -----------------------------------------------------------------------


def _check_kind(kind: str, units: str) -> None:
    if kind not in KINDS:
        raise InvalidInputError(f"unknown figure kind {kind!r}; allowed: {', '.join(KINDS)}")
    if units not in UNITS:
        raise InvalidInputError(f"unknown angle unit {units!r}; allowed: {', '.join(UNITS)}")


def figure(
    items: Sequence[Result | Motion],
    kind: str = "history",
    labels: Sequence[str] | None = None,
    interval: float | None = None,
    units: str = "deg",
    title: str | None = None,
) -> Figure:
    """A matplotlib Figure of ``kind`` (see the module docstring) for one or more plans."""
    from matplotlib.figure import Figure

    _check_kind(kind, units)
    motions = as_motions(items, labels)
    n = max(m.n for m in motions)
    history_size = (3.4 * len(HISTORY_QUANTITIES) + 0.8, 1.9 * (n + 1) + 0.9)
    if kind in ("position", "velocity", "torque"):
        fig = Figure(figsize=(6.4, 1.9 * n + 0.9), layout="constrained")
        draw_history(fig, motions, (kind,), effort=False, units=units)
    elif kind == "effort":
        fig = Figure(figsize=(6.4, 3.6), layout="constrained")
        draw_history(fig, motions, (), effort=True, units=units)
    elif kind == "history":
        fig = Figure(figsize=history_size, layout="constrained")
        draw_history(fig, motions, HISTORY_QUANTITIES, effort=True, units=units)
    elif kind == "strobe":
        fig = Figure(figsize=(4.6 * len(motions) + 0.4, 4.6), layout="constrained")
        draw_strobe(fig, motions, interval)
    else:
        strobe_height = 4.6
        fig = Figure(figsize=(max(history_size[0], 4.6 * len(motions)), history_size[1] + strobe_height))
        fig.set_layout_engine("constrained")
        top, bottom = fig.subfigures(2, 1, height_ratios=[history_size[1], strobe_height])
        draw_history(top, motions, HISTORY_QUANTITIES, effort=True, units=units)
        draw_strobe(bottom, motions, interval)
    if title:
        fig.suptitle(title)
    return fig


def output_format(path: str | Path) -> str:
    """The figure format named by the file extension; InvalidInputError if unsupported."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FORMATS:
        has = f"extension '.{ext}'" if ext else "no extension"
        raise InvalidInputError(
            f"figure file '{path}' has {has}; allowed: {', '.join('.' + f for f in FORMATS)}"
        )
    return ext


def save_figure(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Write ``fig`` to ``path`` (.png, .pdf or .svg) atomically, without timestamps."""
    import matplotlib

    from planner.io import atomic_path

    fmt = output_format(path)
    metadata = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}.get(fmt)
    # a fixed salt makes the SVG's clip-path ids, otherwise random, the same on every run
    with atomic_path(path) as tmp, matplotlib.rc_context({"svg.hashsalt": "fourier-planner"}):
        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=metadata)
    return Path(path)


def plot_files(
    paths: Sequence[str | Path],
    out: str | Path,
    kind: str = "history",
    labels: Sequence[str] | None = None,
    interval: float | None = None,
    units: str = "deg",
    title: str | None = None,
    dpi: int = DPI,
) -> Path:
    """Plot trajectory files into one figure file (what ``fourier-plan plot`` does)."""
    from planner.io import load_result

    output_format(out)
    _check_kind(kind, units)
    results = [load_result(p) for p in paths]
    labels = list(labels) if labels is not None else [Path(p).stem for p in paths]
    return save_figure(figure(results, kind, labels, interval, units, title), out, dpi)
