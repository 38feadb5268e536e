"""The planning problem: a plain, validated, inspectable description of what to plan."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planner.exceptions import InvalidInputError

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot

DEFAULT_SAMPLES = 101
DEFAULT_TF_MIN_S = 0.01


def _vector(value: object, n: int, what: str, joints: tuple[str, ...]) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be {n} numbers, got {value!r}") from None
    if arr.size != n:
        raise InvalidInputError(
            f"{what} has {arr.size} values; robot has {n} planned joints ({', '.join(joints)})"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite numbers, got {arr.tolist()}")
    return arr


def _positive(value: float, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number of seconds > 0, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InvalidInputError(f"{what} must be a finite number of seconds > 0, got {value!r}")
    return v


@dataclass
class Problem:
    """Point-to-point motion of the robot's planned joints from rest state to rest state.

    Joint values in [rad] ([m] for prismatic joints), times in [s], in ``robot.joints``
    order. Boundary accelerations are free unless given (``qdd0``/``qddf``). The final
    time is fixed at ``tf`` unless ``tf_range = (lo, hi)`` makes it free within
    [lo, hi], in which case ``tf`` is the initial guess (default: ``hi``).

    Attributes:
        robot: the robot, with its planned joints and limits.
        q0, qf: initial and final joint positions (n,).
        qd0, qdf: initial and final joint velocities (n,) [rad/s], default zero.
        qdd0, qddf: fixed boundary accelerations (n,) [rad/s^2], or None for free.
        tf: final time [s] (fixed), or initial guess for a free final time.
        tf_range: (lo, hi) bounds [s] of a free final time, or None for fixed tf.
        t0: initial time [s].
        terms: number K >= 0 of Fourier terms per joint.
        samples: odd number N >= 3 of samples for the cost integral and constraints.
        state_box: keep each joint within [min(q0, qf), max(q0, qf)] (paper's case).
        position_limits: keep joints within the URDF position limits.
        weights: per-joint effort weights (n,), J = int sum_i w_i tau_i^2 dt.
        accel_weight: weight of the regulariser int sum_i qdd_i^2 dt (default 0);
            a small value keeps near-inertialess joints (wrists) from wandering.
        time_weight: cost per second of motion [cost unit / s] (default 0), for
            free-final-time problems that trade effort against duration.
        check_factor: the dense check grid has ``check_factor`` x more intervals.
    """

    robot: Robot
    q0: np.ndarray
    qf: np.ndarray
    qd0: np.ndarray | None = None
    qdf: np.ndarray | None = None
    qdd0: np.ndarray | None = None
    qddf: np.ndarray | None = None
    tf: float | None = None
    tf_range: tuple[float, float] | None = None
    t0: float = 0.0
    terms: int = 2
    samples: int = DEFAULT_SAMPLES
    state_box: bool = False
    position_limits: bool = True
    weights: np.ndarray | None = None
    accel_weight: float = 0.0
    time_weight: float = 0.0
    check_factor: int = 10
    _validated: bool = field(default=False, init=False, repr=False)

    def __post_init__(self) -> None:
        self.validate()

    @property
    def n(self) -> int:
        """Number of planned joints."""
        return self.robot.n

    @property
    def free_time(self) -> bool:
        """True when the final time is a decision variable."""
        return self.tf_range is not None

    def validate(self) -> None:
        """Convert and check every field; raise InvalidInputError naming the first bad one."""
        n, joints = self.robot.n, self.robot.joints
        self.q0 = _vector(self.q0, n, "q0", joints)
        self.qf = _vector(self.qf, n, "qf", joints)
        zeros = np.zeros(n)
        self.qd0 = zeros.copy() if self.qd0 is None else _vector(self.qd0, n, "qd0", joints)
        self.qdf = zeros.copy() if self.qdf is None else _vector(self.qdf, n, "qdf", joints)
        if self.qdd0 is not None:
            self.qdd0 = _vector(self.qdd0, n, "qdd0", joints)
        if self.qddf is not None:
            self.qddf = _vector(self.qddf, n, "qddf", joints)
        if not isinstance(self.terms, (int, np.integer)) or isinstance(self.terms, bool):
            raise InvalidInputError(f"terms (K) must be a whole number >= 0, got {self.terms!r}")
        if self.terms < 0:
            raise InvalidInputError(f"terms (K) must be >= 0, got {self.terms}")
        self.terms = int(self.terms)
        if not isinstance(self.samples, (int, np.integer)) or self.samples < 3 or self.samples % 2 == 0:
            raise InvalidInputError(
                f"samples must be an odd whole number >= 3 (Simpson's rule), got {self.samples!r}"
            )
        self.samples = int(self.samples)
        if not isinstance(self.check_factor, (int, np.integer)) or self.check_factor < 1:
            raise InvalidInputError(f"check_factor must be a whole number >= 1, got {self.check_factor!r}")
        try:
            self.t0 = float(self.t0)
        except (TypeError, ValueError):
            raise InvalidInputError(f"t0 must be a number of seconds, got {self.t0!r}") from None
        if not np.isfinite(self.t0):
            raise InvalidInputError(f"t0 must be finite, got {self.t0}")
        if self.tf_range is not None:
            try:
                lo, hi = self.tf_range
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"tf_range must be a pair (lo, hi) of durations [s], got {self.tf_range!r}"
                ) from None
            lo = _positive(lo, "tf_range lower bound")
            hi = float(hi)
            if np.isnan(hi) or hi < lo:
                raise InvalidInputError(f"tf_range upper bound must be >= lower bound {lo}, got {hi}")
            if not np.isfinite(hi) and self.tf is None:
                raise InvalidInputError("tf_range with no upper bound needs an initial guess tf")
            self.tf_range = (lo, hi)
            tf = hi if self.tf is None else _positive(self.tf, "tf")
            if not lo <= tf <= hi:
                raise InvalidInputError(f"initial guess tf = {tf} is outside tf_range [{lo}, {hi}]")
            self.tf = tf
        else:
            self.tf = 1.0 if self.tf is None else _positive(self.tf, "tf")
        if self.tf <= self.t0 or (self.tf_range is not None and self.tf_range[0] <= self.t0):
            raise InvalidInputError(f"final time must be later than t0 = {self.t0} s, got tf = {self.tf}")
        if self.weights is None:
            self.weights = np.ones(n)
        else:
            self.weights = _vector(self.weights, n, "weights", joints)
            if np.any(self.weights < 0):
                raise InvalidInputError(f"weights must be >= 0, got {self.weights.tolist()}")
        for name in ("accel_weight", "time_weight"):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise InvalidInputError(f"{name} must be a number >= 0, got {value!r}") from None
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
            setattr(self, name, value)
        if self.position_limits:
            self.robot.check_within_limits(self.q0, "q0")
            self.robot.check_within_limits(self.qf, "qf")
        self._validated = True
