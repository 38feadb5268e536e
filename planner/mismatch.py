"""Plans a simplified controller can follow: the paper's closed-loop scheme (Figure 9, eq. 18).

A simplified model (some effects neglected, :mod:`planner.simplified`) computes the
torques along the planned trajectory theta(t); they drive the full model open loop
(:mod:`planner.simulate`) to the actual motion theta*(t). The plan's Fourier
coefficients and free boundary accelerations (same basis and boundary conditions as
:class:`planner.nlp.NLP`, whose decision vector is reused) are chosen to minimise

    J = w |theta(tf) - theta*(tf)|^2 + int_{t0}^{tf} |theta - theta*|^2 dt
        [+ w_rf |thetadot(tf) - thetadot*(tf)|^2 + w_r int |thetadot - thetadot*|^2 dt],

w = 100 by default (eq. 18), the error-rate terms optional. J is a sum of squares of
residuals on the sample grid (Simpson weights), so it is solved by
``scipy.optimize.least_squares`` (trust-region reflective, Gauss-Newton steps) on
variables whitened by the plan's own Sobolev metric (:func:`plan_metric`), so a
trust-region step bounds how much the planned motion changes.

Gradients: by default the residual Jacobian comes from forward sensitivity equations
integrated with the state. For S = d(q, qd)/dx,

    d/dt S_q = S_v,   d/dt S_v = dABA/dq S_q + dABA/dv S_v + M^-1 dtau*/dx,
    dtau*/dx = dtau_s/dq dtheta/dx + dtau_s/dqd dthetadot/dx + dtau_s/dqdd dthetaddot/dx,

with ``pinocchio.computeABADerivatives`` for the full model and the simplified model's
exact RNEA-based partials along the plan; S(t0) = 0 since the initial state is fixed.
One augmented integration gives J and its whole Jacobian, about the cost of a few plain
simulations, and its accuracy follows the integration tolerance (with ``"rk4"`` it is
the exact derivative of the discrete RK4 map). ``gradient="finite-difference"`` uses
central differences of the simulated residuals instead (2 nx simulations per Jacobian;
for checking).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from planner.basis import Trajectory
from planner.constraints import problem_constraints
from planner.exceptions import InvalidInputError
from planner.nlp import NLP
from planner.problem import Problem, non_negative
from planner.result import Result
from planner.simplified import SimplifiedDynamics, parse_neglect
from planner.simulate import (
    DEFAULT_RK4_STEPS,
    PlanEvaluator,
    Simulation,
    check_integrator,
    integrate,
    simulate,
    time_average,
)

GRADIENTS = ("sensitivity", "finite-difference")
DEFAULT_FINAL_WEIGHT = 100.0
# Optimisation tolerances: integration errors ~1e-8 rad sit far below the tracking
# errors the optimiser resolves (>~1e-5 rad) and take fewer steps than the reporting
# tolerances 1e-9/1e-11.
OPT_RTOL = 1e-8
OPT_ATOL = 1e-10
# Finite-difference step on the decision variables (Fourier amplitudes [rad],
# boundary accelerations [rad/s^2]): balances truncation against integration noise.
FD_STEP = 1e-5
DEFAULT_MAXITER = 200
# Stop when an iteration improves J by < 0.1 %: J has by then dropped by orders of
# magnitude and the rest is a slow creep along ill-conditioned Fourier directions.
DEFAULT_FTOL = 1e-3
# Stop once sqrt(J / T) < 1e-3 rad (0.06 deg): planned and actual curves coincide on a plot.
DEFAULT_TRACKING_TOL = 1e-3


@dataclass(frozen=True)
class MismatchCost:
    """Weights of the paper's eq. (18) performance index and its optional error-rate terms.

    Attributes:
        final_weight: w on |theta(tf) - theta*(tf)|^2 [1/s] (paper: 100).
        rate_weight: weight on int |thetadot - thetadot*|^2 dt [s^2] (default 0).
        final_rate_weight: weight on |thetadot(tf) - thetadot*(tf)|^2 [s] (default 0).
    """

    final_weight: float = DEFAULT_FINAL_WEIGHT
    rate_weight: float = 0.0
    final_rate_weight: float = 0.0

    def __post_init__(self) -> None:
        for name in ("final_weight", "rate_weight", "final_rate_weight"):
            object.__setattr__(self, name, non_negative(getattr(self, name), name))

    def terms(self, sim: Simulation) -> dict[str, float]:
        """The cost's parts for a simulation on a uniform grid [rad^2 s and similar]."""
        duration = sim.t[-1] - sim.t[0]
        e, ed = sim.error, sim.rate_error
        return {
            "final_error": self.final_weight * float(e[-1] @ e[-1]),
            "integral_error": duration * float(time_average(sim.t, (e**2).sum(axis=1))),
            "final_rate_error": self.final_rate_weight * float(ed[-1] @ ed[-1]),
            "integral_rate_error": self.rate_weight
            * duration
            * float(time_average(sim.t, (ed**2).sum(axis=1))),
        }

    def value(self, sim: Simulation) -> float:
        """J of a simulation."""
        return float(sum(self.terms(sim).values()))


@dataclass(frozen=True)
class TrackingErrors:
    """How well the actual motion follows a plan: errors actual - planned.

    ``final_error`` (n,) [rad] and ``final_rate_error`` (n,) [rad/s] at tf;
    ``rms_error`` and ``max_error`` (n,) [rad] over the motion; ``cost`` the eq. (18)
    J with its ``cost_terms``.
    """

    final_error: np.ndarray
    final_rate_error: np.ndarray
    rms_error: np.ndarray
    max_error: np.ndarray
    cost: float
    cost_terms: dict[str, float]

    @staticmethod
    def of(sim: Simulation, cost: MismatchCost) -> TrackingErrors:
        """Errors and J of one simulation."""
        return TrackingErrors(
            sim.final_error.copy(),
            sim.final_rate_error.copy(),
            sim.rms_error,
            sim.max_error,
            cost.value(sim),
            cost.terms(sim),
        )

    def to_dict(self) -> dict:
        """JSON-ready summary, radians (and degrees for reading)."""
        return {
            "final_error_rad": self.final_error.tolist(),
            "final_error_deg": np.degrees(self.final_error).tolist(),
            "final_rate_error_rad_s": self.final_rate_error.tolist(),
            "rms_error_rad": self.rms_error.tolist(),
            "rms_error_deg": np.degrees(self.rms_error).tolist(),
            "max_error_rad": self.max_error.tolist(),
            "J": self.cost,
            "cost_terms": dict(self.cost_terms),
        }


@dataclass
class MismatchResult:
    """The plan optimised for a simplified model, against the cubic plan it started from.

    ``open_loop``/``closed_loop`` are the tracking errors of the initial (cubic) and
    optimised plans, both re-simulated at the reporting tolerances ``rtol``/``atol``;
    ``initial_simulation``/``simulation`` the corresponding actual motions. ``nit``
    counts Jacobians, ``nfev`` cost evaluations, ``nsim`` all simulations the
    optimiser ran; ``margins`` the worst position-limit / state-box margins of the
    optimised plan on the dense grid (the optimisation itself is unconstrained).
    """

    problem: Problem
    neglect: frozenset[str]
    label: str
    cost: MismatchCost
    x0: np.ndarray
    x: np.ndarray
    initial_trajectory: Trajectory
    trajectory: Trajectory
    initial_simulation: Simulation
    simulation: Simulation
    open_loop: TrackingErrors
    closed_loop: TrackingErrors
    success: bool
    status: str
    message: str
    gradient: str
    nit: int
    nfev: int
    nsim: int
    solve_time_s: float
    margins: dict[str, float] = field(default_factory=dict)

    @property
    def reduction(self) -> float:
        """J(cubic) / J(optimised): how many times better the optimised plan is tracked."""
        return self.open_loop.cost / self.closed_loop.cost if self.closed_loop.cost > 0 else np.inf

    def summary(self) -> str:
        """A few human-readable lines: J, final and RMS errors [deg] of both plans."""
        p = self.problem
        rows = [
            f"robot {p.robot.source or p.robot.name}, simplified model {self.label}, "
            f"tf {self.trajectory.tf:.6g} s",
            f"J = {self.cost.final_weight:g} |e(tf)|^2 + int |e|^2 dt"
            + (f" + {self.cost.final_rate_weight:g} |e'(tf)|^2" if self.cost.final_rate_weight else "")
            + (f" + {self.cost.rate_weight:g} int |e'|^2 dt" if self.cost.rate_weight else "")
            + "  (e = actual - planned)",
            f"{'plan':<12}{'J':>12}   {'final error [deg]':<28}{'RMS error [deg]'}",
        ]
        for name, err in (("cubic", self.open_loop), ("optimised", self.closed_loop)):
            final = " ".join(f"{v:8.4f}" for v in np.degrees(err.final_error))
            rms = " ".join(f"{v:8.4f}" for v in np.degrees(err.rms_error))
            rows.append(f"{name:<12}{err.cost:>12.4g}   {final:<28}{rms}")
        rows.append(
            f"J reduced {self.reduction:.3g}x; status {self.status} ({self.message}); "
            f"{self.nit} iterations, {self.nfev} cost evaluations, {self.nsim} simulations, "
            f"{self.solve_time_s:.1f} s"
        )
        return "\n".join(rows)

    def summary_dict(self) -> dict:
        """JSON-ready summary of the open-loop (cubic) and closed-loop (optimised) errors."""
        p = self.problem
        return {
            "robot": p.robot.source or p.robot.name,
            "joints": list(p.robot.joints),
            "neglect": sorted(self.neglect),
            "model": self.label,
            "weights": {
                "final": self.cost.final_weight,
                "rate": self.cost.rate_weight,
                "final_rate": self.cost.final_rate_weight,
            },
            "tf": self.trajectory.tf,
            "terms": p.terms,
            "samples": p.samples,
            "open_loop": self.open_loop.to_dict(),
            "closed_loop": self.closed_loop.to_dict(),
            "reduction": self.reduction,
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "gradient": self.gradient,
            "iterations": self.nit,
            "evaluations": self.nfev,
            "simulations": self.nsim,
            "solve_time_s": self.solve_time_s,
            "margins": dict(self.margins),
        }

    def to_result(self) -> Result:
        """A planner Result of the optimised plan, for :mod:`planner.io` files.

        ``cost`` is J (eq. 18) of the optimised plan, ``initial_cost`` the cubic's;
        ``tau`` holds the simplified-model torques the controller applies [N m];
        ``extra["simulated"]`` the simulated actual motion (shared convention) and
        ``extra["mismatch"]`` the error summary.
        """
        p = self.problem
        nlp = NLP(p)
        smp = nlp.evaluate(self.x, derivatives=False, dynamics=False)
        tau = SimplifiedDynamics(p.robot, self.neglect).torques(smp.q, smp.qd, smp.qdd)
        sim = self.simulation
        return Result(
            robot=p.robot.source or p.robot.name,
            joints=p.robot.joints,
            trajectory=self.trajectory,
            cost=self.closed_loop.cost,
            initial_cost=self.open_loop.cost,
            success=self.success,
            status=self.status,
            message=self.message,
            method=f"least-squares ({self.gradient})",
            nit=self.nit,
            nfev=self.nfev,
            solve_time_s=self.solve_time_s,
            x=self.x.copy(),
            t=smp.t,
            q=smp.q,
            qd=smp.qd,
            qdd=smp.qdd,
            tau=tau,
            cost_terms=dict(self.closed_loop.cost_terms),
            margins=dict(self.margins),
            extra={
                "simulated": {
                    "label": sim.label,
                    "t": sim.t.tolist(),
                    "q": sim.q.tolist(),
                    "qd": sim.qd.tolist(),
                },
                "torque_model": self.label,
                "mismatch": self.summary_dict(),
            },
        )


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


class _TargetReachedError(Exception):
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


def _status(res) -> tuple[str, bool]:
    if res.status > 0:
        return "success", True
    if res.status == 0:
        return "max_iterations", False
    return "failed", False


def _positive(value: float, what: str, zero_ok: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number, got {value!r}") from None
    if not (np.isfinite(v) and (v > 0 or (zero_ok and v == 0))):
        raise InvalidInputError(f"{what} must be a finite number {'>=' if zero_ok else '>'} 0, got {value!r}")
    return v


def solve_mismatch(
    problem: Problem,
    neglect: str | list[str] | frozenset[str],
    *,
    cost: MismatchCost | None = None,
    gradient: str = "sensitivity",
    integrator: str = "DOP853",
    rtol: float = OPT_RTOL,
    atol: float = OPT_ATOL,
    report_rtol: float = 1e-9,
    report_atol: float = 1e-11,
    rk4_steps: int = DEFAULT_RK4_STEPS,
    maxiter: int = DEFAULT_MAXITER,
    ftol: float = DEFAULT_FTOL,
    tracking_tol: float = DEFAULT_TRACKING_TOL,
    x0: np.ndarray | None = None,
) -> MismatchResult:
    """Optimise the plan of ``problem`` so the full model follows it under the simplified torques.

    Args:
        problem: boundary conditions, fixed final time, Fourier terms K and samples
            (the residual grid); its effort-related fields are not used.
        neglect: effects the controller's model leaves out (see ``planner.simplified.EFFECTS``).
        cost: eq. (18) weights; default w = 100, no error-rate terms.
        gradient: ``"sensitivity"`` (forward sensitivity equations) or ``"finite-difference"``.
        integrator, rtol, atol, rk4_steps: integration inside the optimisation.
        report_rtol, report_atol: tolerances of the final re-simulations of the cubic
            and optimised plans whose errors are reported.
        maxiter: limit on cost (residual) evaluations, ``least_squares`` max_nfev; each
            is one simulation (with sensitivities), plus 2 nx more per Jacobian with
            finite differences.
        ftol: stop when an iteration lowers J by less than this fraction
            (``least_squares`` ftol).
        tracking_tol: stop as soon as the RMS-equivalent error sqrt(J / T) is below
            this [rad] (0: never); the plan is then tracked as well as needed.
        x0: initial decision vector (NLP layout); default the cubic plan.

    Returns:
        A MismatchResult; non-convergence is ``success=False`` with a status, not an error.
    """
    neglect = parse_neglect(neglect)
    cost = MismatchCost() if cost is None else cost
    if gradient not in GRADIENTS:
        raise InvalidInputError(f"unknown gradient {gradient!r}; allowed: {', '.join(GRADIENTS)}")
    if not isinstance(maxiter, (int, np.integer)) or isinstance(maxiter, bool) or maxiter < 1:
        raise InvalidInputError(f"maxiter must be a whole number >= 1, got {maxiter!r}")
    ftol = _positive(ftol, "ftol")
    tracking_tol = _positive(tracking_tol, "tracking_tol", zero_ok=True)
    check_integrator(integrator, report_rtol, report_atol, rk4_steps)
    model = SimplifiedDynamics(problem.robot, neglect)
    objective = MismatchObjective(problem, model, cost, integrator, rtol, atol, rk4_steps)
    nlp = objective.nlp
    guess = nlp.initial_guess() if x0 is None else np.asarray(x0, dtype=float)
    if guess.shape != (nlp.nx,) or not np.all(np.isfinite(guess)):
        raise InvalidInputError(f"x0 must be {nlp.nx} finite numbers, got shape {guess.shape}")
    target = (problem.tf - problem.t0) * tracking_tol**2
    residuals = objective.residuals if gradient == "sensitivity" else objective.plain_residuals
    jacobian = objective.jacobian if gradient == "sensitivity" else objective.finite_difference_jacobian
    evaluations = iterations = 0
    P = plan_metric(nlp, guess)  # x = guess + P u: |du| is the plan's change in [rad s^0.5]

    def jac(u: np.ndarray) -> np.ndarray:
        nonlocal iterations
        iterations += 1
        return jacobian(guess + P @ u) @ P

    def fun(u: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        x = guess + P @ u
        r = residuals(x)
        value = float(r @ r)
        if value <= target:
            raise _TargetReachedError(x, value)
        return r

    start = time.perf_counter()
    x = guess
    try:
        if not np.all(np.isfinite(fun(guess))):
            status, success, message = "failed", False, "the simulation of the initial plan failed"
        else:
            res = least_squares(
                fun, np.zeros(nlp.nx), jac=jac, method="trf", x_scale=1.0,
                ftol=ftol, xtol=1e-12, gtol=1e-12, max_nfev=maxiter,
            )  # fmt: skip
            x = guess + P @ res.x
            status, success = _status(res)
            message = str(res.message)
    except _TargetReachedError as reached:
        x, status, success = reached.x, "success", True
        rms = np.sqrt(reached.cost / (problem.tf - problem.t0))
        message = f"tracking target reached: sqrt(J/T) = {rms:.3g} rad <= {tracking_tol:.3g} rad"
    elapsed = time.perf_counter() - start
    initial_traj, traj = nlp.trajectory(guess), nlp.trajectory(x)

    def report(tr: Trajectory) -> Simulation:
        return simulate(
            problem.robot, tr, model, samples=problem.samples, method=integrator,
            rtol=report_rtol, atol=report_atol, rk4_steps=rk4_steps,
        )  # fmt: skip

    sim0, sim = report(initial_traj), report(traj)
    if not sim.success:
        status, success, message = "failed", False, f"simulation of the optimised plan failed: {sim.message}"
    constraints = problem_constraints(problem)
    dynamics = any(c.needs_dynamics for c in constraints)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=dynamics)
    margins = {c.name: c.worst(dense) for c in constraints}
    violated = [c.name for c in constraints if margins[c.name] < -c.tolerance]
    if violated and success:
        status, success = "constraint_violated", False
        message = "; ".join(f"{name} violated by {-margins[name]:.3g}" for name in violated)
    return MismatchResult(
        problem=problem,
        neglect=neglect,
        label=model.label,
        cost=cost,
        x0=guess,
        x=x,
        initial_trajectory=initial_traj,
        trajectory=traj,
        initial_simulation=sim0,
        simulation=sim,
        open_loop=TrackingErrors.of(sim0, cost),
        closed_loop=TrackingErrors.of(sim, cost),
        success=success,
        status=status,
        message=message,
        gradient=gradient,
        nit=iterations,
        nfev=evaluations,
        nsim=objective.nsim,
        solve_time_s=elapsed,
        margins=margins,
    )
