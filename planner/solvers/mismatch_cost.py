"""The paper's eq. (18) performance index of a plan tracked by a simplified controller, and its parts.

J = w |theta(tf) - theta*(tf)|^2 + int |theta - theta*|^2 dt [rad^2 s]
    [+ w_rf |thetadot(tf) - thetadot*(tf)|^2 + w_r int |thetadot - thetadot*|^2 dt],
theta the plan, theta* the simulated actual motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import non_negative
from planner.dynamics.simulate import Simulation, time_average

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

    def components(self, sim: Simulation) -> dict[str, float]:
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
        return float(sum(self.components(sim).values()))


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
            cost.components(sim),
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
