"""Forward simulation: drive the FULL model with a torque law and compare with the plan.

The paper's open-loop scheme (Figure 7): torques tau*(t) = simplified_ID(theta(t),
thetadot(t), thetaddot(t)) along the PLANNED trajectory are applied to the full model,

    qdd = ABA(q, qd, tau*(t))          (pinocchio.aba on the reduced model),

integrated from the planned initial state by scipy's ``solve_ivp`` (any of its
methods, user tolerances) or by a fixed-step classical Runge-Kutta ("rk4"). The
actual motion theta*(t) is returned on a uniform grid with its errors against the plan.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner._checks import choice, positive_number, whole
from planner.dynamics.inverse import simpson_weights
from planner.dynamics.simplified import SimplifiedDynamics
from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory, fourier_derivatives, hermite_monomials

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot

IVP_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")
INTEGRATORS = (*IVP_METHODS, "rk4")
DEFAULT_RTOL = 1e-9
DEFAULT_ATOL = 1e-11
DEFAULT_RK4_STEPS = 1000

TorqueLaw = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class Simulation:
    """Actual motion of the full model against the plan, on times ``t`` (N,) [s].

    ``q``/``qd`` (N, n) are the actual (simulated) angles [rad] and rates [rad/s];
    ``q_planned``/``qd_planned`` the plan at the same times. Errors are actual minus
    planned. ``success`` is False (with ``message``) if the integrator stopped early;
    the arrays then hold NaN after the failure.
    """

    label: str
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_planned: np.ndarray
    qd_planned: np.ndarray
    method: str
    rtol: float
    atol: float
    nfev: int
    success: bool
    message: str

    @property
    def error(self) -> np.ndarray:
        """Position error (N, n) [rad]: actual - planned."""
        return self.q - self.q_planned

    @property
    def rate_error(self) -> np.ndarray:
        """Velocity error (N, n) [rad/s]: actual - planned."""
        return self.qd - self.qd_planned

    @property
    def final_error(self) -> np.ndarray:
        """Position error at the final time (n,) [rad]."""
        return self.error[-1]

    @property
    def final_rate_error(self) -> np.ndarray:
        """Velocity error at the final time (n,) [rad/s]."""
        return self.rate_error[-1]

    @property
    def rms_error(self) -> np.ndarray:
        """Root mean square over time of the position error, per joint (n,) [rad]."""
        return np.sqrt(time_average(self.t, self.error**2))

    @property
    def max_error(self) -> np.ndarray:
        """Largest absolute position error over time, per joint (n,) [rad]."""
        return np.max(np.abs(self.error), axis=0)


def time_average(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Mean over [t0, tf] of samples (N, ...) on a uniform grid: Simpson if N odd, else trapezoid."""
    duration = t[-1] - t[0]
    if len(t) % 2 == 1 and len(t) >= 3:
        return np.tensordot(simpson_weights(len(t)), values, axes=1)
    dt = np.diff(t).reshape((-1,) + (1,) * (np.ndim(values) - 1))
    return np.sum(0.5 * (values[1:] + values[:-1]) * dt, axis=0) / duration


class PlanEvaluator:
    """Position, rate and acceleration of a plan at ONE time, fast, for ODE right-hand sides.

    ``Trajectory.__call__`` rebuilds the basis matrices at every call; an integrator
    asks for single instants thousands of times. Here the boundary-corrected quintic
    is folded once into monomial coefficients, so one evaluation is a few small dot
    products. ``coefficients`` may be any array (6 + 2K, ...) that maps like the
    trajectory's own (e.g. its derivatives with respect to decision variables).
    """

    def __init__(self, trajectory: Trajectory, coefficients: np.ndarray | None = None) -> None:
        K = trajectory.fourier_terms
        Y = trajectory.coefficients() if coefficients is None else np.asarray(coefficients, dtype=float)
        self.t0, self.duration, self.fourier_terms = trajectory.t0, trajectory.duration, K
        ends = np.array([0.0, 1.0])
        at_ends = np.vstack([fourier_derivatives(ends, K, m)[e] for e in (0, 1) for m in (0, 1, 2)])
        flat = Y.reshape(Y.shape[0], -1)
        self._shape = Y.shape[1:]
        poly = hermite_monomials() @ (flat[:6] - at_ends @ flat[6:])  # (6, m): sum_p C_p s^p
        self._poly = [
            poly,
            poly[1:] * np.arange(1, 6)[:, None],
            poly[2:] * (np.arange(2, 6) * np.arange(1, 5))[:, None],
        ]
        self._a, self._b = flat[6 : 6 + K], flat[6 + K :]
        self._w = np.pi * np.arange(1, K + 1)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(theta, dtheta/dt, d2theta/dt2) at time t [s], each shaped like a coefficient row."""
        T = self.duration
        s = min(max((t - self.t0) / T, 0.0), 1.0)
        powers = s ** np.arange(6)
        out = [powers[: 6 - m] @ self._poly[m] for m in range(3)]
        if self.fourier_terms:
            c, sn = np.cos(self._w * s), np.sin(self._w * s)
            out[0] = out[0] + c @ self._a + sn @ self._b
            out[1] = out[1] + (self._w * c) @ self._b - (self._w * sn) @ self._a
            out[2] = out[2] - (self._w**2 * c) @ self._a - (self._w**2 * sn) @ self._b
        return tuple((v / T**m).reshape(self._shape) for m, v in enumerate(out))


def open_loop_torque(model: SimplifiedDynamics, trajectory: Trajectory) -> TorqueLaw:
    """tau*(t) (n,) [N m]: the simplified model's torques along the planned trajectory."""
    plan = PlanEvaluator(trajectory)

    def law(t: float) -> np.ndarray:
        q, qd, qdd = plan(t)
        return model.torques(q, qd, qdd)[0]

    return law


def check_integrator(method: str, rtol: float, atol: float, rk4_steps: int) -> str:
    """Validate integration options; returns the canonical method name."""
    method = choice(method, "integrator", INTEGRATORS)
    positive_number(rtol, "rtol")
    positive_number(atol, "atol")
    whole(rk4_steps, "rk4 steps", 1)
    return method


def integrate(
    rhs: Callable[[float, np.ndarray], np.ndarray],
    y0: np.ndarray,
    t: np.ndarray,
    method: str = "DOP853",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    rk4_steps: int = DEFAULT_RK4_STEPS,
) -> tuple[np.ndarray, int, bool, str]:
    """Solve y' = rhs(t, y) from y(t[0]) = y0; states at the output times t, shape (N, len(y0)).

    ``"rk4"`` takes ceil(rk4_steps / (N - 1)) equal steps between consecutive output
    times; the other methods are scipy's ``solve_ivp`` with dense output at t.
    Returns (states, rhs evaluations, success, message); failed rows are NaN.
    """
    method = check_integrator(method, rtol, atol, rk4_steps)
    if method != "rk4":
        from scipy.integrate import solve_ivp  # here: importing it takes 0.5 s (CLI start-up)

        sol = solve_ivp(rhs, (t[0], t[-1]), y0, method=method, t_eval=t, rtol=rtol, atol=atol)
        out = np.full((len(t), len(y0)), np.nan)
        out[: sol.y.shape[1]] = sol.y.T
        return out, int(sol.nfev), bool(sol.success), str(sol.message)
    sub = max(1, int(np.ceil(rk4_steps / max(len(t) - 1, 1))))
    out = np.empty((len(t), len(y0)))
    y = np.array(y0, dtype=float)
    out[0] = y
    nfev = 0
    for i in range(len(t) - 1):
        h = (t[i + 1] - t[i]) / sub
        for k in range(sub):
            s = t[i] + k * h
            k1 = rhs(s, y)
            k2 = rhs(s + h / 2, y + h / 2 * k1)
            k3 = rhs(s + h / 2, y + h / 2 * k2)
            k4 = rhs(s + h, y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            nfev += 4
        if not np.all(np.isfinite(y)):
            out[i + 1 :] = np.nan
            return out, nfev, False, f"state became non-finite at t = {t[i + 1]:.6g} s"
        out[i + 1] = y
    return out, nfev, True, f"fixed-step RK4, {sub * (len(t) - 1)} steps"


def _check_samples(samples: int) -> int:
    """At least 2 output samples."""
    return whole(samples, "samples", 2)


def simulate(
    robot: Robot,
    trajectory: Trajectory,
    torque: TorqueLaw | SimplifiedDynamics,
    *,
    samples: int = 101,
    method: str = "DOP853",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    rk4_steps: int = DEFAULT_RK4_STEPS,
    label: str | None = None,
) -> Simulation:
    """Drive the full model of ``robot`` with ``torque`` from the plan's initial state.

    Args:
        robot: the robot; its reduced Pinocchio model is the "real" full model.
        trajectory: the plan; its initial state is the simulation's, its samples the
            reference for the errors.
        torque: a law t [s] -> tau (n,) [N m], or a SimplifiedDynamics, meaning its
            open-loop torques along the plan (paper Figure 7).
        samples: number of uniform output times on [t0, tf] (odd: Simpson RMS).
        method: a ``solve_ivp`` method (default DOP853, efficient at tight
            tolerances) or ``"rk4"`` for fixed steps.
        rtol, atol: ``solve_ivp`` tolerances.
        rk4_steps: total number of RK4 steps over the motion.
        label: description stored in the result; default the simplified model's label.
    """
    samples = _check_samples(samples)
    if trajectory.n != robot.n:
        raise InvalidInputError(f"trajectory has {trajectory.n} joints; robot '{robot.name}' has {robot.n}")
    if isinstance(torque, SimplifiedDynamics):
        if torque.robot.model.nv != robot.n:
            raise InvalidInputError(
                f"the simplified model has {torque.robot.model.nv} joints; robot '{robot.name}' has {robot.n}"
            )
        label = label or f"actual ({torque.label})"
        torque = open_loop_torque(torque, trajectory)
    elif not callable(torque):
        raise InvalidInputError("torque must be a SimplifiedDynamics or a function t -> tau (n,)")
    model = robot.model
    data = model.createData()
    n = robot.n

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:n], y[n:]
        qdd = pin.aba(model, data, robot.configuration(q)[0], v, torque(t))
        return np.concatenate([v, qdd])

    t = np.linspace(trajectory.t0, trajectory.tf, samples)
    y0 = np.concatenate([trajectory(trajectory.t0, 0)[0], trajectory(trajectory.t0, 1)[0]])
    states, nfev, ok, message = integrate(rhs, y0, t, method, rtol, atol, rk4_steps)
    return Simulation(
        label=label or "actual",
        t=t,
        q=states[:, :n],
        qd=states[:, n:],
        q_planned=trajectory(t, 0),
        qd_planned=trajectory(t, 1),
        method=check_integrator(method, rtol, atol, rk4_steps),
        rtol=float(rtol),
        atol=float(atol),
        nfev=nfev,
        success=ok,
        message=message,
    )
