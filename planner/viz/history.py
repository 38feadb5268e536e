"""Time histories: joint positions, velocities, torques per joint, and the effort integrand.

Angles in [deg] or [rad] (``units``), rates per second, torques [N m], effort [N^2 m^2].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from planner.exceptions import InvalidInputError
from planner.viz.motion import Motion

if TYPE_CHECKING:
    from matplotlib.figure import Figure, SubFigure

HISTORY_QUANTITIES = ("position", "velocity", "torque")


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
