"""Bounds on a sampled quantity (positions, rates, torques) as margins g(x) >= 0 at every sample."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.model.units import PRISMATIC_TAG, quantity_unit
from planner.nlp.path import PathConstraint
from planner.nlp.program import Samples

SCREEN_FRACTION = 0.1  # a row joins the NLP once its margin is below this share of the span
ORDERS = {"q": 0, "qd": 1, "qdd": 2, "qddd": 3}  # time-derivative order of each kinematic quantity


@dataclass(frozen=True)
class SampleBounds(PathConstraint):
    """lower_i <= quantity_i(t) <= upper_i at every sample, for finite bounds only.

    ``quantity`` is one of q, qd, qdd, qddd, tau. Samples whose value the boundary
    conditions fix (``fixed_start``/``fixed_end``) are left out of the solver's
    rows, because no decision variable can move them; the dense check reads them.
    ``tolerance`` is the violation [quantity's unit] accepted on the dense grid.
    ``joints`` (names) and ``prismatic`` (per joint: values in [m], torques in [N]) only
    serve messages.
    """

    name: str
    quantity: str
    lower: np.ndarray
    upper: np.ndarray
    fixed_start: bool = False
    fixed_end: bool = False
    tolerance: float = 1e-6
    joints: tuple[str, ...] = ()
    prismatic: tuple[bool, ...] = ()

    @property
    def needs_dynamics(self) -> bool:
        """True when the constraint reads torques (RNEA) rather than kinematics only."""
        return self.quantity == "tau"

    @property
    def kinematic_order(self) -> int | None:
        """0..3 for q, qd, qdd, qddd; None for torques (they need RNEA, not a root of the basis)."""
        return ORDERS.get(self.quantity)

    @property
    def affine_in_coefficients(self) -> bool:
        """True for q, qd, qdd, qddd (linear in the basis coefficients); torques are not (RNEA)."""
        return self.quantity in ORDERS

    def bounded_joints(self) -> np.ndarray:
        """Joints with a finite lower or upper bound."""
        return np.flatnonzero(np.isfinite(self.lower) | np.isfinite(self.upper))

    def joint_columns(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(joint, sign) of each column, lower sides (+1) then upper (-1)."""
        lo, hi = np.flatnonzero(np.isfinite(self.lower)), np.flatnonzero(np.isfinite(self.upper))
        return np.concatenate([lo, hi]), np.concatenate([np.ones(lo.size), -np.ones(hi.size)])

    @property
    def screened(self) -> bool:
        """Only torque rows are screened: kinematic bounds are affine in x (fixed tf) and cheap,
        and keeping all their rows stops near-inertialess joints from running wild in a round.
        """
        return self.quantity == "tau"

    @property
    def unit(self) -> str:  # type: ignore[override]
        """Unit of the bounded quantity (of a revolute joint's: see :meth:`joint_unit`)."""
        return quantity_unit(self.quantity)

    def joint_unit(self, joint: int) -> str:
        """Unit of the bounded quantity at ``joint``: [m], [m/s], ..., [N] if it is prismatic."""
        return quantity_unit(self.quantity, self._slides(joint))

    def _slides(self, joint: int) -> bool:
        return joint < len(self.prismatic) and bool(self.prismatic[joint])

    def worst_by_key(self, smp: Samples) -> dict[str, float]:
        """The worst margin of the revolute joints under ``name`` [rad, rad/s, ..., N m], and of the
        prismatic ones under ``name[prismatic]`` [m, m/s, ..., N]: one number never mixes the two."""
        slides = np.array([self._slides(j) for j in self.joint_columns()[0]], dtype=bool)
        if not slides.any():
            return super().worst_by_key(smp)
        worst = self.worst_columns(smp)
        out = {self.name: float(worst[~slides].min())} if np.any(~slides) else {}
        out[f"{self.name}[{PRISMATIC_TAG}]"] = float(worst[slides].min())
        return out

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
        lo, hi = np.flatnonzero(np.isfinite(self.lower)), np.flatnonzero(np.isfinite(self.upper))
        full = jac[:, np.concatenate([lo, hi])]  # (N, columns, nx): one gather, then the upper sides' sign
        np.negative(full[:, lo.size :], out=full[:, lo.size :])
        return full.reshape(-1, jac.shape[2]) if active is None else full[active]

    def screen(self, smp: Samples) -> np.ndarray:
        """Solver rows worth keeping, (rows, columns) mask: margin below a share of the span."""
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        span = np.where(lo & hi, self.upper - self.lower, np.nan)
        one_sided = np.maximum(np.abs(np.where(lo, self.lower, self.upper)), 1.0)
        span = np.where(np.isnan(span) | (span <= 0), one_sided, span)
        distance = SCREEN_FRACTION * np.concatenate([span[lo], span[hi]])
        return self.margin_matrix(smp, solver=True) < distance[None, :]

    def backoff(self) -> np.ndarray:
        """BACKOFF x tolerance, but at most a quarter of a two-sided bound's width (a zero-width
        state box, q0 = qf for a joint, stays feasible)."""
        lo, hi = np.isfinite(self.lower), np.isfinite(self.upper)
        width = np.where(lo & hi, self.upper - self.lower, np.inf)
        half = np.minimum(super().backoff()[0], 0.25 * width)
        return np.concatenate([half[lo], half[hi]])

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
            f"{self.name}: {what} by up to {-m[row, col]:.3g} {self.joint_unit(joint)} at joint {name} "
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
