"""Constraints as margins g(x) >= 0 on the samples, one small class per kind.

A margin is in the constrained quantity's own unit (e.g. [rad] for positions, [N m]
for torques, [m] for obstacle distances): positive means satisfied, negative is the
violation. The same code computes margins on the solver's samples and on the dense
check grid, so the check reads the closed form between samples, not the solver's
view of it.

Each constraint has columns (a joint and side of a bound, a pair of bodies) and each
sample a row; the solver may screen out entries far from active (``active`` masks,
(rows, columns)) to keep the NLP small; the dense check always reads them all.
:class:`PathConstraint` holds what every kind shares (worst margins, dense-grid
exchange points, messages).
"""

from __future__ import annotations

import numpy as np

from planner.nlp.program import Samples

BACKOFF = 0.1  # share of the tolerance the solver keeps as margin at its points (see backoff)
TAPER_S = 0.01  # ... tapered to 0 over this much normalised time next to a fixed boundary sample


class PathConstraint:
    """Margins (N, columns) >= 0 along the path; subclasses give the matrix, its Jacobian, a screen.

    Subclasses set ``name``, ``tolerance`` (violation accepted on the dense grid, in
    the margin's unit), ``fixed_start``/``fixed_end`` (boundary samples no decision
    variable can move: left out of the solver's rows) and ``needs_dynamics``.
    """

    name: str
    tolerance: float
    fixed_start: bool
    fixed_end: bool
    unit: str = ""

    @property
    def needs_dynamics(self) -> bool:
        """True when the constraint reads torques (RNEA) rather than kinematics only."""
        return False

    @property
    def kinematic_order(self) -> int | None:
        """Time-derivative order (0..3) of the bounded joint quantity, or None for any other kind.

        A kinematic bound's worst values lie at the roots of the next derivative of the
        closed form, which the certification finds exactly; other kinds are searched.
        """
        return None

    @property
    def affine_in_coefficients(self) -> bool:
        """True when the margins are affine in the trajectory's coefficients at a fixed final time.

        Their Jacobian is then the same at every x (the solver builds it once); False for
        any kind that is not (torques, distances).
        """
        return False

    def bounded_joints(self) -> np.ndarray:
        """Joints (indices) a kinematic bound limits; empty for any other kind."""
        return np.empty(0, dtype=int)

    def joint_columns(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(joint, sign) per column when each column's margin is sign x one joint's sampled quantity
        plus a constant (bounds: the solver keeps their rows in that form); else None."""
        return None

    @property
    def screened(self) -> bool:
        """True when the solver gets only the rows :meth:`screen` keeps; False: every row."""
        return True

    @property
    def columns(self) -> int:
        """Number of columns."""
        raise NotImplementedError

    def _rows(self, smp: Samples, solver: bool) -> slice:
        return self._row_slice(len(smp.s), solver)

    def _row_slice(self, points: int, solver: bool) -> slice:
        start = 1 if (solver and self.fixed_start) else 0
        return slice(start, points - (1 if (solver and self.fixed_end) else 0))

    def solver_points(self, values: np.ndarray) -> np.ndarray:
        """The entries of ``values`` (one per point of a grid) at the solver's points of that grid."""
        return values[self._row_slice(len(values), True)]

    def margin_matrix(self, smp: Samples, solver: bool = False) -> np.ndarray:
        """Margins (N, columns); without the fixed boundary rows when ``solver``."""
        raise NotImplementedError

    def backoff(self) -> np.ndarray:
        """Margin (columns,) the solver must keep at its points, in the margin's unit: BACKOFF x tolerance.

        The check reads the worst instants between the solver's points, which move a
        little with every re-solve; asking the solver for a tenth of the tolerance at its
        points leaves room for that shift (and for the solver's own
        feasibility accuracy), so the exchange rounds end certified.
        """
        return np.full(self.columns, BACKOFF * self.tolerance)

    def solver_backoff(self, smp: Samples) -> np.ndarray:
        """The backoff (rows, columns) asked at the solver's rows: :meth:`backoff` x (d / TAPER_S)^3
        within TAPER_S of a fixed boundary sample (d the normalised time to it), else x 1.

        At a fixed end the margin is what the boundary conditions make it, often 0 (a state
        box starts and ends on its bound) and it grows like t^2 or t^3 from there: a full
        backoff at points close to that end asks for more than any trajectory gives, and
        the solver stalls at a violation of a tenth of the tolerance (seeded ur5, panda,
        kinova and z1 moves with the state box: 21 of 40 "failed" or "infeasible"). The dense check
        still reads the true margins there.
        """
        s = np.asarray(smp.s, dtype=float)[self._rows(smp, True)]
        share = np.ones(s.size)
        if self.fixed_start:
            share = np.minimum(share, np.clip(s / TAPER_S, 0.0, 1.0) ** 3)
        if self.fixed_end:
            share = np.minimum(share, np.clip((1.0 - s) / TAPER_S, 0.0, 1.0) ** 3)
        return share[:, None] * self.backoff()[None, :]

    def margins(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """Solver rows: margins less :meth:`solver_backoff` at the used samples, of the ``active`` entries."""
        m = self.margin_matrix(smp, solver=True) - self.solver_backoff(smp)
        return m.ravel() if active is None else m[active]

    def jacobian(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """d margins / dx, (rows, nx), in the order of :meth:`margins`."""
        raise NotImplementedError

    def screen(self, smp: Samples) -> np.ndarray:
        """Solver entries (rows, columns) worth keeping at the trajectory ``smp`` samples.

        SLSQP's cost grows fast with the number of inequality rows, and rows far from
        their bound cannot become active within a round; any row the screen leaves
        out is still checked on the dense grid and joins the next round if violated.
        """
        raise NotImplementedError

    def column_scale(self) -> np.ndarray:
        """Typical size (columns,) of each column's margin, in its unit: 1 unless overridden."""
        return np.ones(self.columns)

    def worst_columns(self, smp: Samples) -> np.ndarray:
        """Smallest margin of each column over every sample of ``smp``."""
        m = self.margin_matrix(smp)
        return m.min(axis=0) if m.size else np.full(self.columns, np.inf)

    def worst(self, smp: Samples) -> float:
        """Smallest margin over every sample, +inf when nothing is bounded."""
        m = self.margin_matrix(smp)
        return float(m.min()) if m.size else np.inf

    def worst_by_key(self, smp: Samples) -> dict[str, float]:
        """:meth:`worst` under the constraint's name: its entry (or entries) in ``Result.margins``."""
        return {self.name: self.worst(smp)}

    def worst_instants(self, smp: Samples) -> np.ndarray:
        """Normalised times (sorted, unique) of the local worst violations beyond ``tolerance``."""
        m = self.margin_matrix(smp)
        if m.size == 0:
            return np.empty(0)
        pad = np.full((1, m.shape[1]), np.inf)
        padded = np.vstack([pad, m, pad])
        local_min = (m <= padded[:-2]) & (m <= padded[2:]) & (m < -self.tolerance)
        return np.unique(smp.s[np.nonzero(local_min)[0]])

    def violation_points(self, smp: Samples, window: float = 0.0) -> np.ndarray:
        """Normalised times around the local worst violations beyond ``tolerance``.

        Used on the dense grid: every grid point within ``window`` of a local worst
        violation becomes a constraint point (an exchange method for the
        semi-infinite constraint), so the next solve certifies that stretch.
        """
        worst = self.worst_instants(smp)
        if worst.size == 0:
            return worst
        near = np.abs(smp.s[:, None] - worst[None, :]).min(axis=1) <= window + 1e-12
        return smp.s[near]

    def column_label(self, column: int) -> str:
        """Where column ``column`` is, for messages (a joint, a pair of bodies)."""
        return f"column {column}"

    def describe(self, smp: Samples) -> str:
        """One line on the worst violation in ``smp``: what, by how much, where, when."""
        m = self.margin_matrix(smp)
        row, col = np.unravel_index(int(np.argmin(m)), m.shape)
        return (
            f"{self.name}: violated by up to {-m[row, col]:.3g} {self.unit} at {self.column_label(col)} "
            f"(t = {smp.t[row]:.3g} s)"
        )

    def severity(self, smp: Samples) -> float:
        """Violation relative to the constraint's scale, to rank constraints in messages."""
        return -self.worst(smp)
