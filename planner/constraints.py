"""Constraints as margins g(x) >= 0 on the samples, one small class per kind.

A margin is in the constrained quantity's own unit (e.g. [rad] for positions):
positive means satisfied, negative is the violation. The same code computes margins
on the solver's samples and on the dense check grid, so the check reads the closed
form between samples, not the solver's view of it.

Each bound is a column (joint, side) and each sample a row; the solver may screen out
entries far from active (``active`` masks) to keep the NLP small; the dense check
always reads them all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.nlp import Samples
from planner.problem import Problem

SCREEN_FRACTION = 0.1  # a row joins the NLP once its margin is below this share of the span


@dataclass(frozen=True)
class SampleBounds:
    """lower_i <= quantity_i(t) <= upper_i at every sample, for finite bounds only.

    ``quantity`` is one of q, qd, qdd, qddd, tau. Samples whose value the boundary
    conditions fix (``fixed_start``/``fixed_end``) are left out of the solver's
    rows, because no decision variable can move them; the dense check reads them.
    ``tolerance`` is the violation [quantity's unit] accepted on the dense grid.
    """

    name: str
    quantity: str
    lower: np.ndarray
    upper: np.ndarray
    fixed_start: bool = False
    fixed_end: bool = False
    tolerance: float = 1e-6

    @property
    def needs_dynamics(self) -> bool:
        """True when the constraint reads torques (RNEA) rather than kinematics only."""
        return self.quantity == "tau"

    @property
    def columns(self) -> int:
        """Number of (joint, side) columns with a finite bound."""
        return int(np.isfinite(self.lower).sum() + np.isfinite(self.upper).sum())

    def _rows(self, smp: Samples, solver: bool) -> slice:
        start = 1 if (solver and self.fixed_start) else 0
        stop = len(smp.s) - (1 if (solver and self.fixed_end) else 0)
        return slice(start, stop)

    def margin_matrix(self, smp: Samples, solver: bool = False) -> np.ndarray:
        """Margins (N, columns): value - lower for finite lowers, then upper - value."""
        v = smp.value(self.quantity)[self._rows(smp, solver)]
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        return np.hstack([v[:, lo] - self.lower[lo], self.upper[hi] - v[:, hi]])

    def margins(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """Solver rows: margins at the used samples, of the ``active`` (row, column) entries."""
        m = self.margin_matrix(smp, solver=True)
        return m.ravel() if active is None else m[active]

    def jacobian(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """d margins / dx, (rows, nx), in the order of :meth:`margins`."""
        jac = smp.jacobian(self.quantity)[self._rows(smp, True)]
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        full = np.concatenate([jac[:, lo], -jac[:, hi]], axis=1)  # (N, columns, nx)
        return full.reshape(-1, jac.shape[2]) if active is None else full[active]

    def screen(self, smp: Samples) -> np.ndarray:
        """Solver rows worth keeping, (rows, columns) mask: margin below a share of the span.

        SLSQP's cost grows fast with the number of inequality rows, and rows far from
        their bound cannot become active within a round; any row the screen leaves
        out is still checked on the dense grid and joins the next round if violated.
        """
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        span = np.where(lo & hi, self.upper - self.lower, np.nan)
        one_sided = np.maximum(np.abs(np.where(lo, self.lower, self.upper)), 1.0)
        span = np.where(np.isnan(span) | (span <= 0), one_sided, span)
        distance = SCREEN_FRACTION * np.concatenate([span[lo], span[hi]])
        return self.margin_matrix(smp, solver=True) < distance[None, :]

    def worst_columns(self, smp: Samples) -> np.ndarray:
        """Smallest margin of each column over every sample of ``smp``."""
        m = self.margin_matrix(smp)
        return m.min(axis=0) if m.size else np.full(self.columns, np.inf)

    def worst(self, smp: Samples) -> float:
        """Smallest margin over every sample, +inf when nothing is bounded."""
        m = self.margin_matrix(smp)
        return float(m.min()) if m.size else np.inf

    def violation_points(self, smp: Samples, window: float = 0.0) -> np.ndarray:
        """Normalised times around the local worst violations beyond ``tolerance``.

        Used on the dense grid: every grid point within ``window`` of a local worst
        violation becomes a constraint point (an exchange method for the
        semi-infinite constraint), so the next solve certifies that stretch.
        """
        m = self.margin_matrix(smp)
        if m.size == 0:
            return np.empty(0)
        pad = np.full((1, m.shape[1]), np.inf)
        padded = np.vstack([pad, m, pad])
        local_min = (m <= padded[:-2]) & (m <= padded[2:]) & (m < -self.tolerance)
        worst = np.unique(smp.s[np.nonzero(local_min)[0]])
        if worst.size == 0:
            return worst
        near = np.abs(smp.s[:, None] - worst[None, :]).min(axis=1) <= window + 1e-12
        return smp.s[near]


def problem_constraints(problem: Problem) -> list[SampleBounds]:
    """The constraints a Problem asks for, in a fixed order."""
    out: list[SampleBounds] = []
    robot = problem.robot
    if problem.position_limits and (np.isfinite(robot.lower).any() or np.isfinite(robot.upper).any()):
        out.append(SampleBounds("position_limits", "q", robot.lower, robot.upper, True, True))
    if problem.state_box:
        lo = np.minimum(problem.q0, problem.qf)
        hi = np.maximum(problem.q0, problem.qf)
        out.append(SampleBounds("state_box", "q", lo, hi, True, True))
    return out
