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

from dataclasses import dataclass

import numpy as np

from planner.nlp import Samples
from planner.problem import Problem

SCREEN_FRACTION = 0.1  # a row joins the NLP once its margin is below this share of the span

UNITS = {"q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "qddd": "rad/s^3", "tau": "N m"}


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
    def screened(self) -> bool:
        """True when the solver gets only the rows :meth:`screen` keeps; False: every row."""
        return True

    @property
    def columns(self) -> int:
        """Number of columns."""
        raise NotImplementedError

    def _rows(self, smp: Samples, solver: bool) -> slice:
        start = 1 if (solver and self.fixed_start) else 0
        stop = len(smp.s) - (1 if (solver and self.fixed_end) else 0)
        return slice(start, stop)

    def margin_matrix(self, smp: Samples, solver: bool = False) -> np.ndarray:
        """Margins (N, columns); without the fixed boundary rows when ``solver``."""
        raise NotImplementedError

    def margins(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """Solver rows: margins at the used samples, of the ``active`` (row, column) entries."""
        m = self.margin_matrix(smp, solver=True)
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


@dataclass(frozen=True)
class SampleBounds(PathConstraint):
    """lower_i <= quantity_i(t) <= upper_i at every sample, for finite bounds only.

    ``quantity`` is one of q, qd, qdd, qddd, tau. Samples whose value the boundary
    conditions fix (``fixed_start``/``fixed_end``) are left out of the solver's
    rows, because no decision variable can move them; the dense check reads them.
    ``tolerance`` is the violation [quantity's unit] accepted on the dense grid.
    ``joints`` (names) only serve messages.
    """

    name: str
    quantity: str
    lower: np.ndarray
    upper: np.ndarray
    fixed_start: bool = False
    fixed_end: bool = False
    tolerance: float = 1e-6
    joints: tuple[str, ...] = ()

    @property
    def needs_dynamics(self) -> bool:
        """True when the constraint reads torques (RNEA) rather than kinematics only."""
        return self.quantity == "tau"

    @property
    def screened(self) -> bool:
        """Only torque rows are screened: kinematic bounds are affine in x (fixed tf) and cheap,
        and keeping all their rows stops near-inertialess joints from running wild in a round.
        """
        return self.quantity == "tau"

    @property
    def unit(self) -> str:  # type: ignore[override]
        """Unit of the bounded quantity."""
        return UNITS.get(self.quantity, "")

    @property
    def columns(self) -> int:
        """Number of (joint, side) columns with a finite bound."""
        return int(np.isfinite(self.lower).sum() + np.isfinite(self.upper).sum())

    def margin_matrix(self, smp: Samples, solver: bool = False) -> np.ndarray:
        """Margins (N, columns): value - lower for finite lowers, then upper - value."""
        v = smp.value(self.quantity)[self._rows(smp, solver)]
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        return np.hstack([v[:, lo] - self.lower[lo], self.upper[hi] - v[:, hi]])

    def jacobian(self, smp: Samples, active: np.ndarray | None = None) -> np.ndarray:
        """d margins / dx, (rows, nx), in the order of :meth:`margins`."""
        jac = smp.jacobian(self.quantity)[self._rows(smp, True)]
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        full = np.concatenate([jac[:, lo], -jac[:, hi]], axis=1)  # (N, columns, nx)
        return full.reshape(-1, jac.shape[2]) if active is None else full[active]

    def screen(self, smp: Samples) -> np.ndarray:
        """Solver rows worth keeping, (rows, columns) mask: margin below a share of the span."""
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        span = np.where(lo & hi, self.upper - self.lower, np.nan)
        one_sided = np.maximum(np.abs(np.where(lo, self.lower, self.upper)), 1.0)
        span = np.where(np.isnan(span) | (span <= 0), one_sided, span)
        distance = SCREEN_FRACTION * np.concatenate([span[lo], span[hi]])
        return self.margin_matrix(smp, solver=True) < distance[None, :]

    def column_scale(self) -> np.ndarray:
        """Size of each bound (at least 1e-3), lower bounds first like the columns."""
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        return np.maximum(np.abs(np.concatenate([self.lower[lo], self.upper[hi]])), 1e-3)

    def _column_joint(self, column: int) -> tuple[int, str]:
        lo, hi = np.flatnonzero(np.isfinite(self.lower)), np.flatnonzero(np.isfinite(self.upper))
        return (int(lo[column]), "lower") if column < lo.size else (int(hi[column - lo.size]), "upper")

    def column_label(self, column: int) -> str:
        """The joint (by name when known) and which side of its bound."""
        joint, side = self._column_joint(column)
        name = self.joints[joint] if joint < len(self.joints) else f"#{joint}"
        return f"joint {name} ({side} bound)"

    def describe(self, smp: Samples) -> str:
        """E.g. 'torque_limits: |tau| exceeds the limit by up to 12.3 N m at joint shoulder_lift_joint'."""
        m = self.margin_matrix(smp)
        row, col = np.unravel_index(int(np.argmin(m)), m.shape)
        joint, side = self._column_joint(int(col))
        name = self.joints[joint] if joint < len(self.joints) else f"#{joint}"
        symmetric = np.isfinite(self.lower[joint]) and np.isclose(-self.lower[joint], self.upper[joint])
        what = (
            f"|{self.quantity}| exceeds the limit"
            if symmetric
            else f"{self.quantity} leaves its {side} bound"
        )
        return (
            f"{self.name}: {what} by up to {-m[row, col]:.3g} {self.unit} at joint {name} "
            f"(t = {smp.t[row]:.3g} s)"
        )

    def severity(self, smp: Samples) -> float:
        """Worst violation relative to the size of the violated bound."""
        m = self.margin_matrix(smp)
        if m.size == 0:
            return -np.inf
        bounds = np.abs(
            np.concatenate([self.lower[np.isfinite(self.lower)], self.upper[np.isfinite(self.upper)]])
        )
        return float(np.max(-m / np.maximum(bounds, 1e-3)[None, :]))


def _limit_bounds(limits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return -limits, limits.copy()


def problem_constraints(problem: Problem) -> list[PathConstraint]:
    """The constraints a Problem asks for, in a fixed order.

    Kinematic limits first, then torques, then distances (obstacles, self-collision).
    Boundary samples that the problem fixes are marked so the solver skips them: q
    at the start (and the end unless the final state is free), qd at both ends,
    qdd where the user fixed it, tau at the start if qdd0 is fixed (at the end if
    qddf and the final configuration are fixed).
    """
    out: list[PathConstraint] = []
    robot, p = problem.robot, problem
    joints = robot.joints
    fixed_q_end = not p.free_final
    if p.position_limits and (np.isfinite(robot.lower).any() or np.isfinite(robot.upper).any()):
        out.append(
            SampleBounds("position_limits", "q", robot.lower, robot.upper, True, fixed_q_end, joints=joints)
        )
    if p.state_box:
        lo = np.minimum(p.q0, p.qf)
        hi = np.maximum(p.q0, p.qf)
        out.append(SampleBounds("state_box", "q", lo, hi, True, True, joints=joints))
    fixed_a0, fixed_af = p.qdd0 is not None, p.qddf is not None
    kinds = [
        ("velocity_limits", "qd", p.velocity_limits, True, True),
        ("acceleration_limits", "qdd", p.accel_limits, fixed_a0, fixed_af),
        ("jerk_limits", "qddd", p.jerk_limits, False, False),
        ("torque_limits", "tau", p.torque_limits, fixed_a0, fixed_af and fixed_q_end),
    ]
    for name, quantity, limits, start, end in kinds:
        if np.isfinite(limits).any():
            out.append(SampleBounds(name, quantity, *_limit_bounds(limits), start, end, joints=joints))
    if p.obstacles or p.self_collision:
        from planner.collision import distance_constraints

        out.extend(distance_constraints(p))
    return out
