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
from pathlib import Path
from typing import TYPE_CHECKING

from planner._checks import whole
from planner._files import atomic_path, check_output_path
from planner.exceptions import InvalidInputError
from planner.model.result import Result
from planner.viz.history import HISTORY_QUANTITIES, draw_history
from planner.viz.motion import Motion, as_motions
from planner.viz.strobe import DEFAULT_INTERVAL_S, SPATIAL_EXPOSURES, draw_strobe, exposure_times, plane_basis

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_INTERVAL_S",
    "DPI",
    "FORMATS",
    "KINDS",
    "SPATIAL_EXPOSURES",
    "UNITS",
    "Motion",
    "exposure_times",
    "figure",
    "output_format",
    "plane_basis",
    "plot_files",
    "save_figure",
]

KINDS = ("history", "position", "velocity", "torque", "effort", "strobe", "all")
FORMATS = ("png", "pdf", "svg")
UNITS = ("deg", "rad")
DPI = 110
DPI_RANGE = (10, 1200)  # PNG resolutions [dots per inch] allowed: beyond 1200 a figure needs gigabytes


def _check_kind(kind: str, units: str) -> None:
    """InvalidInputError for an unknown figure kind or angle unit."""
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

    fmt = output_format(path)
    lo, hi = DPI_RANGE
    dpi = whole(dpi, "dpi", lo, maximum=hi, detail=f" of dots per inch in {lo}..{hi}")
    metadata = {"pdf": {"CreationDate": None}, "svg": {"Date": None}}.get(fmt)
    # The format's backend is imported before the temporary file exists: a signal arriving
    # during that import would surface as an ImportError instead of a clean interruption.
    from matplotlib.backend_bases import get_registered_canvas_class

    get_registered_canvas_class(fmt)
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
    check_output_path(out, "figure file")
    output_format(out)
    whole(
        dpi,
        "dpi",
        DPI_RANGE[0],
        maximum=DPI_RANGE[1],
        detail=f" of dots per inch in {DPI_RANGE[0]}..{DPI_RANGE[1]}",
    )
    _check_kind(kind, units)
    results = [Result.load(p) for p in paths]
    labels = list(labels) if labels is not None else [Path(p).stem for p in paths]
    return save_figure(figure(results, kind, labels, interval, units, title), out, dpi)
