"""The QP subproblem of the SQP (:mod:`planner.solvers.sqp_core`): elastic, whitened, over a working set.

At a point x with model Hessian Hk (positive definite), penalty rho and worst
violation theta, the subproblem in (d, v) is::

    minimise   1/2 d^T Hk d + grad^T d + rho v
    subject to g_k + J_k d + v >= 0 (rows k of the working set),  |h + Jh d| <= v,
               lower - x <= d <= upper - x,  0 <= v <= theta

One elastic variable v keeps it feasible whatever the linearisation (an infeasible
start, incompatible rows). It is whitened (d = L^-T u, Hk = L L^T) so the QP solver
sees the identity Hessian, and it sees only a working set of rows: those active at
the previous subproblem and the most violated now; the solution is checked against
every row's linearisation, violated rows join and the QP is solved again. The last
QP is thus exactly the QP over all rows, at the price of a few tens of them. The rows
that join are the most violated, max(n, 20) after each of the first GROW_AFTER QPs
and then twice as many after each next one: a step that crosses thousands of
near-duplicate rows of neighbouring points then needs a few more QPs, where a fixed
number ran out of rounds (MAX_GENERATION) and failed the subproblem again and again
(bench_reliability's ur10 state-box move 2 after certification: 60 rounds of 36 of its
23,076 rows were too few, five times; now its largest subproblem takes 17 QPs and
4,657 rows, and the solve 1.1 s instead of 6.6 s). Doubling from the first round instead is as fast
there but changes the path of solves that never needed it (z1's K = 5 move 0: 84 -> 283
iterations to the same cost, a crawl along its limits).

The elastic variable reaches the solvers as v = theta w, w in [0, 1]. Unscaled, its
bound at a point on its equalities to 1e-10 was 1e-10 wide, the size of the solvers'
own tolerance: daqp called such QPs infeasible and piqp ran out of iterations, both on
167 of the 492 subproblems of xarm7's pose goal in bench_reliability, each a lost
iteration (325 iterations, 14.7 s; scaled, 75 iterations, 1.6 s, the same cost).

Back-ends (measured on the 61 subproblems of the README ur5 problem, 9-142 rows, 37
variables, one thread): daqp (dual active set) 0.36 ms a QP, piqp (dense interior
point) 2.0 ms, proxsuite (dense proximal ALM) 6.4 ms warm-started (its box mode
stalls when warm-started: v's bounds are a row). On the full 3,588-row QP at the
cubic guess: proxsuite 1.2 s cold, piqp 72-95 ms, clarabel 343 ms, osqp 23 s; the
working set cuts that to 2-5 ms. daqp runs with proximal regularisation
(DAQP_PROX): without it, it cycles on the degenerate rows of neighbouring samples;
if it still fails, piqp solves that QP.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cholesky, solve_triangular

from planner.solvers.row_blocks import JointRows, StackedRows

QP_TOL = 1e-10  # primal tolerance of the subproblems, scaled units
MAX_GENERATION = 60  # working-set rounds per subproblem
GROW_AFTER = 8  # rounds adding max(n, 20) rows; each later round adds twice the previous one's
BIG = 1e20  # "no bound" for the QP solvers
QP_BACKENDS = ("daqp", "piqp", "proxsuite")
# daqp's proximal-point outer iterations (weight relative to the whitened, identity Hessian):
# the same QP solution, but no cycling on the degenerate rows of neighbouring samples,
# which without it sent 26 of the README ur5 problem's 91 QPs to piqp (0 with it).
DAQP_PROX = 1e-6
DAQP_PROX_TOL = 1e-10  # its outer iterations stop there (default 1e-6: KKT residuals of 1e-6)
# After DAQP_FAILURES failures of daqp in a row, the next DAQP_SKIP subproblems go to piqp at
# once: a failing daqp solve costs 44 ms and piqp's 6 ms (bravo7 with torque limits below its
# gravity torques, heading for "infeasible": 740 of 1460 daqp solves failed, 64 of 78 s).
DAQP_FAILURES, DAQP_SKIP = 3, 20


@dataclass
class Point:
    """A point of the SQP: cost, rows, worst violation; derivatives once evaluated."""

    x: np.ndarray
    f: float
    g: np.ndarray
    h: np.ndarray
    theta: float
    grad: np.ndarray | None = None
    H: np.ndarray | None = None
    J: np.ndarray | StackedRows | JointRows | None = None
    Jh: np.ndarray | None = None


@dataclass
class Step:
    """A QP solution: step d, elastic v, and the multipliers (>= 0 on active lower bounds)."""

    d: np.ndarray
    v: float
    ok: bool
    rows: np.ndarray  # working-set rows the multipliers ``lam`` belong to
    lam: np.ndarray
    lam_eq: np.ndarray


def _forward(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """L^-1 B for lower-triangular L (no finiteness scan: the core checks H and grad, and a
    non-finite row only makes the QP fail, which the core handles)."""
    return solve_triangular(L, B, lower=True, check_finite=False)


def violation(g: np.ndarray, h: np.ndarray) -> float:
    """Worst violation: max(0, -min g, max |h|)."""
    worst = 0.0
    if g.size:
        worst = max(worst, -float(g.min()))
    if h.size:
        worst = max(worst, float(np.abs(h).max()))
    return worst


class Subproblem:
    """The elastic QP over a working set of rows, solved by a real QP solver, warm-started."""

    def __init__(self, backend: str, deadline: float | None = None) -> None:
        if backend not in QP_BACKENDS:
            raise ValueError(f"unknown QP backend {backend!r}")
        self.backend = backend
        self.deadline = deadline  # time.perf_counter() after which no further working-set round starts
        self.working = np.empty(0, dtype=int)  # inequality rows kept between subproblems
        self.duals: dict[int, float] = {}
        self.qp_solves = 0
        self.fallbacks = 0
        self.daqp_failures = 0  # daqp's failures in a row
        self.skip_daqp = 0  # subproblems left that go to piqp at once

    def solve(self, p: Point, Hk: np.ndarray, rho: float, lo: np.ndarray, hi: np.ndarray) -> Step:
        """The QP step at point ``p`` with model Hessian ``Hk`` (positive definite) and penalty ``rho``.

        The QP is whitened first (d = L^-T u, Hk = L L^T), so the QP solver sees the
        identity Hessian: first-order and proximal QP methods need a handful of
        iterations then, however ill-conditioned Hk is. With no row needed (no
        equality, no bound, no linearised row violated) the step is Newton's, and no
        QP is solved at all.
        """
        n, m, ne = p.x.size, p.g.size, p.h.size
        failed = Step(np.zeros(n), 0.0, False, np.empty(0, dtype=int), np.empty(0), np.empty(0))
        try:
            L = cholesky(Hk, lower=True, check_finite=False)  # the core checks H and grad
        except np.linalg.LinAlgError:
            return failed
        gw = _forward(L, p.grad)
        bounded = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
        Wb = _forward(L, np.eye(n)[:, bounded]).T if bounded.size else None
        Jhw = _forward(L, p.Jh.T).T if ne else None
        rows = np.empty(0, dtype=int)
        if m:  # the rows active last time plus the most violated ones now
            violated = np.flatnonzero(p.g < 0)
            violated = violated[np.argsort(p.g[violated], kind="stable")][: max(2 * n, 20)]
            member = np.zeros(m, dtype=bool)  # rows in the working set (masks, not set operations)
            member[self.working[self.working < m]] = True
            member[violated] = True
            rows = np.flatnonzero(member)
        for generation in range(MAX_GENERATION):
            if generation and self.deadline is not None and time.perf_counter() >= self.deadline:
                return failed  # the time limit: the core stops at the top of its loop (one QP late at most)
            if rows.size == 0 and ne == 0 and bounded.size == 0:
                u, v, z, ok = -gw, 0.0, np.empty(0), True
            else:
                Jw = _forward(L, p.J[rows].T).T if rows.size else np.zeros((0, n))
                u, v, z, ok = self._qp(p, gw, Jw, Jhw, Wb, bounded, rho, lo, hi, rows)
            if not ok:
                return failed
            d = solve_triangular(L.T, u, lower=False, check_finite=False)  # back substitution
            if not m:
                break
            lin_all = p.g + p.J @ d + v
            bad = np.flatnonzero((lin_all < -10 * QP_TOL * (1.0 + np.abs(p.g))) & ~member)
            if bad.size == 0:
                break
            joining = max(n, 20) << max(0, generation - GROW_AFTER)
            bad = bad[np.argsort(lin_all[bad], kind="stable")][:joining]
            member[bad] = True
            rows = np.flatnonzero(member)
        else:
            return failed
        lam = z[: rows.size]
        lam_eq = z[rows.size : rows.size + ne] + z[rows.size + ne : rows.size + 2 * ne]
        if m:
            slack = p.g[rows] + p.J[rows] @ d + v
            keep = (np.abs(lam) > 1e-12) | (slack < 1e-6 * (1.0 + np.abs(p.g[rows])))
            self.working = rows[keep]
            self.duals = {int(r): float(zr) for r, zr in zip(rows[keep], lam[keep], strict=True)}
        return Step(d, v, True, rows, lam, lam_eq)

    def _qp(self, p: Point, gw, Jw, Jhw, Wb, bounded, rho, lo, hi, rows):
        """The whitened elastic QP in (u, v = span w), 0 <= w <= 1 (module docstring); returns
        (u, v, multipliers of its rows, ok)."""
        n, ne, nr, nb = p.x.size, p.h.size, rows.size, bounded.size
        span = p.theta if p.theta > 0 else 1.0  # theta = 0: w's bounds are [0, 0]
        C = np.zeros((nr + 2 * ne + nb, n + 1))
        lower = np.full(C.shape[0], -BIG)
        upper = np.full(C.shape[0], BIG)
        C[:nr, :n], C[:nr, n], lower[:nr] = Jw, span, -p.g[rows]
        if ne:
            C[nr : nr + ne, :n], C[nr : nr + ne, n], lower[nr : nr + ne] = Jhw, span, -p.h
            C[nr + ne : nr + 2 * ne, :n], C[nr + ne : nr + 2 * ne, n] = Jhw, -span
            upper[nr + ne : nr + 2 * ne] = -p.h
        if nb:
            C[nr + 2 * ne :, :n] = Wb
            lower[nr + 2 * ne :] = np.where(np.isfinite(lo[bounded]), lo[bounded] - p.x[bounded], -BIG)
            upper[nr + 2 * ne :] = np.where(np.isfinite(hi[bounded]), hi[bounded] - p.x[bounded], BIG)
        H = np.eye(n + 1)
        H[n, n] = 1e-12
        q = np.append(gw, rho * span)
        xlo = np.full(n + 1, -BIG)
        xhi = np.full(n + 1, BIG)
        xlo[n], xhi[n] = 0.0, 1.0 if p.theta > 0 else 0.0
        self.qp_solves += 1

        def feasible(y: np.ndarray) -> bool:  # the QP solver's answer meets its own rows
            cy, tol = C @ y, 1e-8 * (1.0 + np.abs(lower))
            return bool(np.all(np.isfinite(y)) and np.all(cy >= lower - tol)
                        and np.all(cy <= upper + 1e-8 * (1.0 + np.abs(upper)))
                        and -1e-8 <= y[n] <= xhi[n] + 1e-8)  # fmt: skip

        if self.backend == "daqp" and self.skip_daqp > 0:  # daqp keeps failing here: piqp for a while
            self.skip_daqp -= 1
            self.fallbacks += 1
            y, z, ok = self._piqp(H, q, C, lower, upper, xlo, xhi)
        elif self.backend == "daqp":
            y, z, ok = self._daqp(H, q, C, lower, upper, xlo, xhi)
            failed = not (ok and feasible(y))
            self.daqp_failures = self.daqp_failures + 1 if failed else 0
            if self.daqp_failures >= DAQP_FAILURES:
                self.skip_daqp, self.daqp_failures = DAQP_SKIP, 0
            if failed:  # rarely, with DAQP_PROX: piqp solves that QP
                self.fallbacks += 1
                y, z, ok = self._piqp(H, q, C, lower, upper, xlo, xhi)
        elif self.backend == "piqp":
            y, z, ok = self._piqp(H, q, C, lower, upper, xlo, xhi)
        else:
            y, z, ok = self._proxsuite(H, q, C, lower, upper, xlo, xhi, rows)
        ok = ok and feasible(y)
        return y[:n].copy(), span * min(max(float(y[n]), 0.0), xhi[n]), z, ok

    def _proxsuite(self, H, q, C, lower, upper, xlo, xhi, rows):
        from proxsuite import proxqp

        # The elastic variable's bounds as a row: proxsuite 0.8's box mode stalls when
        # warm-started (thousands of iterations on a QP it solves in 16 cold).
        n = H.shape[0]
        C = np.vstack([C, np.eye(n)[-1:]])
        lower, upper = np.append(lower, xlo[-1]), np.append(upper, xhi[-1])
        qp = proxqp.dense.QP(n, 0, C.shape[0])
        qp.settings.eps_abs = QP_TOL
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 1000
        qp.settings.verbose = False
        qp.init(H, q, None, None, C, lower, upper)
        z0 = np.zeros(C.shape[0])
        for i, r in enumerate(rows):
            z0[i] = -self.duals.get(int(r), 0.0)  # proxsuite's z is minus the multiplier
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
        qp.solve(np.zeros(H.shape[0]), None, z0)
        ok = qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        return qp.results.x, -qp.results.z[:-1], ok

    def _daqp(self, H, q, C, lower, upper, xlo, xhi):
        from ctypes import c_int

        import daqp

        H = H.copy()
        H[-1, -1] = 1e-8  # daqp wants a positive definite Hessian; rho v dominates this
        bu = np.concatenate([np.minimum(xhi, 1e30), np.minimum(upper, 1e30)])
        bl = np.concatenate([np.maximum(xlo, -1e30), np.maximum(lower, -1e30)])
        sense = np.zeros(bu.size, dtype=c_int)
        x, _, flag, info = daqp.solve(
            H,
            q,
            np.ascontiguousarray(C),
            bu,
            bl,
            sense,
            primal_tol=QP_TOL,
            iter_limit=10000,
            eps_prox=DAQP_PROX,
            eta_prox=DAQP_PROX_TOL,
        )
        ok = flag in (1, 2) and np.all(np.isfinite(x))
        lam = -np.asarray(info["lam"])[H.shape[0] :]  # daqp: negative on active lower bounds
        return np.asarray(x), lam, ok

    def _piqp(self, H, q, C, lower, upper, xlo, xhi):
        import piqp

        s = piqp.DenseSolver()
        s.settings.eps_abs = QP_TOL
        s.settings.eps_rel = 0.0
        s.settings.max_iter = 1000
        inf = lambda b: np.where(b >= BIG, np.inf, np.where(b <= -BIG, -np.inf, b))  # noqa: E731
        s.setup(
            np.asfortranarray(H), q, None, None, np.asfortranarray(C), inf(lower), inf(upper),
            inf(xlo), inf(xhi),
        )  # fmt: skip
        ok = s.solve() == piqp.PIQP_SOLVED
        return s.result.x, np.asarray(s.result.z_l) - np.asarray(s.result.z_u), ok
