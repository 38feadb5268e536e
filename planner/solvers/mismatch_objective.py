"""Residuals of eq. (18) for least squares, with their Jacobian from forward sensitivity equations.

For S = d(q, qd)/dx,

    d/dt S_q = S_v,   d/dt S_v = dABA/dq S_q + dABA/dv S_v + M^-1 dtau*/dx,
    dtau*/dx = dtau_s/dq dtheta/dx + dtau_s/dqd dthetadot/dx + dtau_s/dqdd dthetaddot/dx,

with ``pinocchio.computeABADerivatives`` for the full model and the simplified model's
exact RNEA-based partials along the plan; S(t0) = 0 since the initial state is fixed.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from planner.dynamics.simplified import SimplifiedDynamics
from planner.dynamics.simulate import DEFAULT_RK4_STEPS, PlanEvaluator, check_integrator, integrate
from planner.exceptions import InvalidInputError
from planner.model.problem import Problem
from planner.nlp.program import NLP
from planner.solvers.mismatch_cost import FD_STEP, OPT_ATOL, OPT_RTOL, MismatchCost


class MismatchObjective:
    """Residuals r(x) with J = |r|^2, and their Jacobian, for one problem and simplified model.

    r = [sqrt(w) e(tf), sqrt(T W_k) e(t_k), sqrt(w_rf) edot(tf), sqrt(w_r T W_k) edot(t_k)]
    with e = theta* - theta on the problem's sample grid and W_k the Simpson weights,
    so |r|^2 is J by Simpson's rule. One ``pinocchio.Data`` per model, reused.
    """

    def __init__(
        self,
        problem: Problem,
        model: SimplifiedDynamics,
        cost: MismatchCost,
        integrator: str = "DOP853",
        rtol: float = OPT_RTOL,
        atol: float = OPT_ATOL,
        rk4_steps: int = DEFAULT_RK4_STEPS,
    ) -> None:
        if problem.free_time:
            raise InvalidInputError(
                "model-mismatch planning needs a fixed final time (tf), not a free one (tf_range/--tf-max)"
            )
        self.problem, self.model, self.cost = problem, model, cost
        self.integrator = check_integrator(integrator, rtol, atol, rk4_steps)
        self.rtol, self.atol, self.rk4_steps = rtol, atol, rk4_steps
        self.nlp = NLP(problem)
        self.data = problem.robot.model.createData()
        T = problem.tf - problem.t0
        w = np.sqrt(T * self.nlp.weights)  # (N,)
        self._scales = (
            np.sqrt(cost.final_weight),
            w,
            np.sqrt(cost.final_rate_weight),
            np.sqrt(cost.rate_weight) * w,
        )
        self._rates = cost.rate_weight > 0 or cost.final_rate_weight > 0
        # The trajectory is affine in x (fixed tf): unit differences give dY/dx exactly.
        x0 = self.nlp.initial_guess()
        Y0 = self.nlp.trajectory(x0).coefficients()
        eye = np.eye(self.nlp.nx)
        self.dY = np.stack(
            [self.nlp.trajectory(x0 + eye[k]).coefficients() - Y0 for k in range(self.nlp.nx)], axis=2
        )
        self._cache: tuple[bytes, np.ndarray, np.ndarray | None] | None = None
        self.nsim = 0
        self.rhs_evaluations = 0

    @property
    def nx(self) -> int:
        """Number of decision variables."""
        return self.nlp.nx

    def _stack(self, e: np.ndarray, ed: np.ndarray) -> np.ndarray:
        """Residuals (m, ...) from errors e, ed (N, n, ...): final error, then the integral samples."""
        fw, w, frw, rw = self._scales
        tail = e.shape[2:]
        column = (-1,) + (1,) * (e.ndim - 1)  # Simpson weights along the sample axis
        parts = [fw * e[-1], w.reshape(column) * e]
        if self._rates:
            parts += [frw * ed[-1], rw.reshape(column) * ed]
        return np.concatenate([part.reshape((-1, *tail)) for part in parts])

    def simulate_states(self, x: np.ndarray, sensitivities: bool) -> tuple[np.ndarray, bool]:
        """Actual states (N, 2n [+ 2 n nx]) on the sample grid for plan x, and success."""
        p, robot, nlp = self.problem, self.problem.robot, self.nlp
        traj = nlp.trajectory(x)
        plan = PlanEvaluator(traj)
        n, nx = p.n, nlp.nx
        model, data, simplified = robot.model, self.data, self.model
        if sensitivities:
            dplan = PlanEvaluator(traj, self.dY)

            def rhs(t: float, y: np.ndarray) -> np.ndarray:
                q, v = y[:n], y[n : 2 * n]
                Sq = y[2 * n : 2 * n + n * nx].reshape(n, nx)
                Sv = y[2 * n + n * nx :].reshape(n, nx)
                qp, qdp, qddp = plan(t)
                dqp, dqdp, dqddp = dplan(t)
                tau, Dq, Dv, Da = (m[0] for m in simplified.derivatives(qp, qdp, qddp))
                dtau = Dq @ dqp + Dv @ dqdp + Da @ dqddp
                a_q, a_v, minv = pin.computeABADerivatives(model, data, robot.configuration(q)[0], v, tau)
                dSv = a_q @ Sq + a_v @ Sv + minv @ dtau
                return np.concatenate([v, data.ddq, Sv.reshape(-1), dSv.reshape(-1)])

            y0 = np.zeros(2 * n * (1 + nx))
        else:

            def rhs(t: float, y: np.ndarray) -> np.ndarray:
                q, v = y[:n], y[n:]
                tau = simplified.torques(*plan(t))[0]
                return np.concatenate([v, pin.aba(model, data, robot.configuration(q)[0], v, tau)])

            y0 = np.zeros(2 * n)
        y0[:n], y0[n : 2 * n] = p.q0, p.qd0
        t = p.t0 + (p.tf - p.t0) * nlp.grid
        states, nfev, ok, _ = integrate(rhs, y0, t, self.integrator, self.rtol, self.atol, self.rk4_steps)
        self.rhs_evaluations += nfev
        self.nsim += 1
        return states, ok and bool(np.all(np.isfinite(states)))

    def evaluate(self, x: np.ndarray, jacobian: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Residuals (m,) and, if asked, their Jacobian (m, nx); NaN where the simulation failed."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if self._cache is not None and self._cache[0] == key and (self._cache[2] is not None or not jacobian):
            return self._cache[1], self._cache[2]
        n, nx = self.problem.n, self.nx
        smp = self.nlp.evaluate(x, derivatives=jacobian, dynamics=False)
        states, ok = self.simulate_states(x, sensitivities=jacobian)
        e = states[:, :n] - smp.q
        ed = states[:, n : 2 * n] - smp.qd
        r = self._stack(e, ed)
        J = None
        if jacobian:
            N = len(smp.t)
            Sq = states[:, 2 * n : 2 * n + n * nx].reshape(N, n, nx) - smp.dq
            Sv = states[:, 2 * n + n * nx :].reshape(N, n, nx) - smp.dqd
            J = self._stack(Sq, Sv)
        if not ok:
            r = np.full_like(r, np.nan)
        self._cache = (key, r, J)
        return r, J

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """r(x); with sensitivities on, the Jacobian at x is computed and cached on the way."""
        return self.evaluate(x, jacobian=True)[0]

    def plain_residuals(self, x: np.ndarray) -> np.ndarray:
        """r(x) from a plain simulation (no sensitivities)."""
        return self.evaluate(x, jacobian=False)[0]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """dr/dx (m, nx) from the sensitivity equations."""
        return self.evaluate(x, jacobian=True)[1]

    def finite_difference_jacobian(self, x: np.ndarray, step: float = FD_STEP) -> np.ndarray:
        """dr/dx (m, nx) by central differences of plain simulations."""
        x = np.asarray(x, dtype=float)
        cols = []
        for k in range(self.nx):
            dx = np.zeros(self.nx)
            dx[k] = step
            cols.append((self.plain_residuals(x + dx) - self.plain_residuals(x - dx)) / (2 * step))
        return np.stack(cols, axis=1)


class TargetReachedError(Exception):
    """Raised inside the residual function once J is below the target: stop there."""

    def __init__(self, x: np.ndarray, cost: float) -> None:
        super().__init__()
        self.x, self.cost = x, cost


def plan_metric(nlp: NLP, x: np.ndarray) -> np.ndarray:
    """Matrix P (nx, nx) such that x = x0 + P u changes the plan by |u| in a Sobolev norm.

    |u|^2 = int |dtheta|^2 + T^2 |dthetadot|^2 + T^4 |dthetaddot|^2 dt [rad^2 s]. The
    Fourier terms minus their Hermite corrections are nearly dependent, so raw
    coefficients (some reach thousands) make a poor trust region; in u a step bounds
    the change of the planned motion, its rates and accelerations (which set how fast
    the dynamics, and so the integration, get). The plan is affine in x: P is exact.
    """
    smp = nlp.evaluate(x, derivatives=True, dynamics=False)
    T = smp.duration
    root = np.sqrt(T * nlp.weights)[:, None, None]
    gram = sum(
        np.einsum("jrx,jry->xy", root * T**m * d, root * T**m * d)
        for m, d in enumerate((smp.dq, smp.dqd, smp.dqdd))
    )
    ridge = 1e-12 * np.trace(gram) / nlp.nx
    return np.linalg.inv(np.linalg.cholesky(gram + ridge * np.eye(nlp.nx)).T)
