"""Peer A: Hermite-Simpson direct collocation in CasADi, solved by IPOPT.

The transcription a user would write with CasADi for this problem: states
(q, qd) and the acceleration u = qdd as the control, on ``intervals`` intervals with
knots and midpoints (2 N + 1 points); torques tau = RNEA(q, qd, u) at every point
(:mod:`benchmarks.peers.casadi_rnea`, since the PyPI wheel has no pinocchio.casadi);
cost sum_k h/6 (L_k + 4 L_k+1/2 + L_k+1), L = sum_i w_i tau_i^2 (+ a sum_i u_i^2 when the
case has an acceleration weight a; Simpson, like ours).
Hermite-Simpson defects (separated form) tie the points; with u as the control they
are linear. Boundary: q, qd fixed at both ends, boundary accelerations free. Limits:
positions and velocities as variable bounds, torques as constraints, all at the
2 N + 1 points only. IPOPT with CasADi's exact Hessian (MUMPS).

:meth:`Collocation.trajectory` turns a solution into the continuous trajectory it
stands for: u quadratic on each interval through its three points, qd and q its
exact integrals (C2, and equal to the knot values when the defects hold), which the
shared evaluator then judges between the points too.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from benchmarks.common.evaluate import Case
from benchmarks.peers.casadi_rnea import rnea_function

DEFAULT_INTERVALS = 100


@dataclass
class CollocationResult:
    """One IPOPT solve: its status, iterations, time and the points' (q, qd, u) arrays (P, n)."""

    status: str
    success: bool
    iterations: int
    solve_time_s: float
    objective: float
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray


class Collocation:
    """Build once (symbolic NLP + IPOPT instance), solve many times from different guesses."""

    def __init__(
        self,
        case: Case,
        intervals: int = DEFAULT_INTERVALS,
        tol: float = 1e-8,
        max_iter: int = 3000,
        max_wall_time_s: float | None = None,
    ) -> None:
        start = time.perf_counter()
        self.case, self.intervals = case, intervals
        n, N = case.n, intervals
        P = 2 * N + 1
        self.h = (case.tf - case.t0) / N
        self.t = np.linspace(case.t0, case.tf, P)
        rnea = rnea_function(case.robot.model)
        Q, QD, U = (ca.MX.sym(s, n, P) for s in ("Q", "QD", "U"))
        tau = rnea.map(P)(Q, QD, U)  # (n, P)
        simpson = np.zeros(P)
        simpson[0:-1:2] += 1.0
        simpson[2::2] += 1.0
        simpson[1::2] += 4.0
        simpson *= self.h / 6.0
        weighted = ca.DM(case.weights).T @ (tau**2)  # (1, P)
        if case.accel_weight > 0:  # optional regulariser a int sum_i qdd_i^2 dt
            weighted = weighted + case.accel_weight * ca.sum1(U**2)
        objective = weighted @ ca.DM(simpson)
        a, m, b = slice(0, -1, 2), slice(1, None, 2), slice(2, None, 2)
        h = self.h
        defects = [
            QD[:, m] - (QD[:, a] + QD[:, b]) / 2 - h / 8 * (U[:, a] - U[:, b]),
            Q[:, m] - (Q[:, a] + Q[:, b]) / 2 - h / 8 * (QD[:, a] - QD[:, b]),
            QD[:, b] - QD[:, a] - h / 6 * (U[:, a] + 4 * U[:, m] + U[:, b]),
            Q[:, b] - Q[:, a] - h / 6 * (QD[:, a] + 4 * QD[:, m] + QD[:, b]),
        ]
        g = [ca.vec(d) for d in defects]
        lbg = [np.zeros(n * N)] * 4
        ubg = [np.zeros(n * N)] * 4
        limited = np.isfinite(case.torque_limit)
        self.torque_rows = int(limited.sum()) * P
        if limited.any():
            rows = np.flatnonzero(limited)
            g.append(ca.vec(tau[rows.tolist(), :]))
            lim = np.repeat(case.torque_limit[rows][:, None], P, axis=1).reshape(-1, order="F")
            lbg.append(-lim)
            ubg.append(lim)
        x = ca.vertcat(ca.vec(Q), ca.vec(QD), ca.vec(U))
        self._shape = (n, P)
        lo = np.concatenate(
            [
                self._bounds(case.lower, case.q0, case.qf),
                self._bounds(-case.velocity_limit, case.qd0, case.qdf),
                np.full(n * P, -np.inf),
            ]
        )
        hi = np.concatenate(
            [
                self._bounds(case.upper, case.q0, case.qf),
                self._bounds(case.velocity_limit, case.qd0, case.qdf),
                np.full(n * P, np.inf),
            ]
        )
        self.lbx, self.ubx = lo, hi
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.nx, self.ng = int(x.size1()), int(self.lbg.size)
        options = {
            "print_time": False,
            "ipopt": {"print_level": 0, "tol": tol, "max_iter": max_iter, "sb": "yes"},
        }
        if max_wall_time_s:
            options["ipopt"]["max_wall_time"] = float(max_wall_time_s)
        self.solver = ca.nlpsol(
            "hermite_simpson", "ipopt", {"x": x, "f": objective, "g": ca.vertcat(*g)}, options
        )
        self.build_time_s = time.perf_counter() - start

    def _bounds(self, limit: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
        P = self._shape[1]
        out = np.repeat(np.asarray(limit, float)[:, None], P, axis=1)
        out[:, 0], out[:, -1] = first, last
        return out.reshape(-1, order="F")

    def guess(self, trajectory) -> np.ndarray:
        """Decision vector from a callable ``trajectory(t, order) -> (P, n)`` at the points."""
        parts = [np.asarray(trajectory(self.t, k)).T.reshape(-1, order="F") for k in range(3)]
        return np.concatenate(parts)

    def solve(self, x0: np.ndarray) -> CollocationResult:
        start = time.perf_counter()
        sol = self.solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).reshape(-1)
        n, P = self._shape
        Q, QD, U = (x[k * n * P : (k + 1) * n * P].reshape((n, P), order="F").T for k in range(3))
        return CollocationResult(
            status=str(stats["return_status"]),
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            solve_time_s=elapsed,
            objective=float(sol["f"]),
            t=self.t.copy(),
            q=Q,
            qd=QD,
            u=U,
        )

    def trajectory(self, res: CollocationResult):
        """The continuous trajectory of a solution: callable (t, order) -> (len(t), n), order 0..2."""
        h, t0, N = self.h, self.case.t0, self.intervals
        qa, qda, ua = res.q[0:-1:2], res.qd[0:-1:2], res.u[0:-1:2]
        um, ub = res.u[1::2], res.u[2::2]
        c1 = (-3 * ua + 4 * um - ub) / h
        c2 = 2 * (ua - 2 * um + ub) / h**2

        def evaluate(t, order: int = 0) -> np.ndarray:
            t = np.atleast_1d(np.asarray(t, dtype=float))
            k = np.clip(np.floor((t - t0) / h).astype(int), 0, N - 1)
            s = (np.clip(t, t0, self.case.tf) - t0 - k * h)[:, None]
            if order == 0:
                return qa[k] + qda[k] * s + ua[k] * s**2 / 2 + c1[k] * s**3 / 6 + c2[k] * s**4 / 12
            if order == 1:
                return qda[k] + ua[k] * s + c1[k] * s**2 / 2 + c2[k] * s**3 / 3
            if order == 2:
                return ua[k] + c1[k] * s + c2[k] * s**2
            raise ValueError(f"order must be 0, 1 or 2, got {order}")

        return evaluate
