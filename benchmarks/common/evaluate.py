"""ONE evaluator for every solver's trajectory, so that costs and violations are comparable.

Whatever produced a trajectory (our Fourier planner, a collocation NLP, a shooting
solver's torques simulated forward), it is judged here on the same fine grid:

- effort J = int sum_i w_i tau_i^2 dt [N^2 m^2 s] by composite Simpson's rule over
  ``points`` (odd, default 2001) instants, tau from Pinocchio's RNEA at (q, qd, qdd),
  and the objective J + a int sum_i qdd_i^2 dt where a case has an acceleration
  weight a (a regulariser, as ``Problem(accel_weight=a)``);
- final-state error |q(tf) - qf|_inf [rad] and |qd(tf) - qdf|_inf [rad/s];
- worst violation of the position, velocity and torque limits over the same grid,
  in the limit's unit and as a fraction of the limit.

Nothing of a solver's own bookkeeping (its quadrature, its nodes, its cost scaling)
enters these numbers.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
import pinocchio as pin

DEFAULT_POINTS = 2001


@dataclass(frozen=True)
class Case:
    """What a trajectory is judged against: robot, boundary states, duration, weights, limits.

    Joint values in [rad], velocities [rad/s], torques [N m], in ``robot.joints`` order;
    limits are +-inf where there are none.
    """

    name: str
    robot: object  # robots.Robot
    q0: np.ndarray
    qf: np.ndarray
    tf: float
    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity_limit: np.ndarray
    torque_limit: np.ndarray
    t0: float = 0.0
    accel_weight: float = 0.0  # regulariser a int sum_i qdd_i^2 dt added to the objective
    qd0: np.ndarray = field(default=None)  # type: ignore[assignment]
    qdf: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        zeros = np.zeros(len(self.q0))
        for name in ("qd0", "qdf"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, zeros.copy())

    @property
    def n(self) -> int:
        return len(self.q0)

    @staticmethod
    def from_problem(name: str, problem) -> Case:
        """The Case of a fixed-final-time, joint-space planner.Problem (public fields only)."""
        if problem.free_time or problem.goal is not None:
            raise ValueError("peers are compared on fixed-tf, joint-space problems only")
        robot = problem.robot
        n = robot.n
        lower = robot.lower if problem.position_limits else np.full(n, -np.inf)
        upper = robot.upper if problem.position_limits else np.full(n, np.inf)
        if problem.state_box:
            lower = np.maximum(lower, np.minimum(problem.q0, problem.qf))
            upper = np.minimum(upper, np.maximum(problem.q0, problem.qf))
        return Case(
            name=name,
            robot=robot,
            q0=np.asarray(problem.q0, float),
            qf=np.asarray(problem.qf, float),
            tf=float(problem.tf),
            t0=float(problem.t0),
            qd0=np.asarray(problem.qd0, float),
            qdf=np.asarray(problem.qdf, float),
            weights=np.asarray(problem.weights, float),
            lower=np.asarray(lower, float),
            upper=np.asarray(upper, float),
            velocity_limit=np.asarray(problem.velocity_limits, float),
            torque_limit=np.asarray(problem.torque_limits, float),
            accel_weight=float(problem.accel_weight),
        )


@dataclass
class Evaluation:
    """The shared judgement of one trajectory (see the module docstring for units)."""

    cost: float  # effort
    objective: float  # effort + accel_weight int |qdd|^2: what the solvers minimise
    final_q_error: float
    final_qd_error: float
    start_q_error: float
    start_qd_error: float
    violation: dict[str, float]  # worst excess over the limit, in its unit (0 = within)
    relative_violation: dict[str, float]  # the same as a fraction of that joint's limit
    worst_kind: str
    worst_relative: float
    peak_torque: list[float]
    points: int

    @property
    def final_error(self) -> float:
        """max(|q(tf) - qf|_inf [rad], |qd(tf) - qdf|_inf [rad/s])."""
        return max(self.final_q_error, self.final_qd_error)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["final_error"] = self.final_error
        return out


def grid(case: Case, points: int = DEFAULT_POINTS) -> np.ndarray:
    """The evaluation instants: ``points`` (odd) evenly spaced from t0 to tf."""
    if points < 3 or points % 2 == 0:
        raise ValueError(f"points must be odd and >= 3 (Simpson's rule), got {points}")
    return np.linspace(case.t0, case.tf, points)


def simpson(values: np.ndarray, t: np.ndarray) -> float:
    """Composite Simpson integral of ``values`` over the evenly spaced odd grid ``t``."""
    h = (t[-1] - t[0]) / (len(t) - 1)
    w = np.ones(len(t))
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return float(h / 3.0 * w @ values)


def torques(robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Joint torques (N, n) [N m] by Pinocchio's RNEA (gravity included) at each instant."""
    model = robot.model
    data = model.createData()
    config = robot.configuration(q)
    return np.array([pin.rnea(model, data, c, v, a).copy() for c, v, a in zip(config, qd, qdd, strict=True)])


def evaluate_samples(
    case: Case, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, tau: np.ndarray | None = None
) -> Evaluation:
    """Judge a trajectory sampled at the instants ``t`` = :func:`grid` (arrays (N, n)).

    ``tau`` is computed by RNEA unless given (it must then be RNEA's torques at
    the same samples; pass it only to avoid computing them twice).
    """
    t, q, qd, qdd = (np.asarray(v, dtype=float) for v in (t, q, qd, qdd))
    expected = grid(case, len(t))
    if t.shape != expected.shape or np.abs(t - expected).max() > 1e-9 * max(1.0, case.tf):
        raise ValueError("samples must be on the evaluation grid (evaluate.grid)")
    tau = torques(case.robot, q, qd, qdd) if tau is None else np.asarray(tau, dtype=float)
    cost = simpson((tau**2) @ case.weights, t)
    over = {
        "position": np.maximum(np.maximum(case.lower - q, q - case.upper), 0.0),
        "velocity": np.maximum(np.abs(qd) - case.velocity_limit, 0.0),
        "torque": np.maximum(np.abs(tau) - case.torque_limit, 0.0),
    }
    scale = {
        "position": np.maximum(case.upper - case.lower, 1e-12),
        "velocity": case.velocity_limit,
        "torque": case.torque_limit,
    }
    violation = {k: float(v.max()) for k, v in over.items()}
    relative = {}
    for k, v in over.items():
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(np.isfinite(scale[k]), v / scale[k], 0.0)
        relative[k] = float(r.max())
    worst = max(relative, key=relative.get)
    return Evaluation(
        cost=cost,
        objective=cost + case.accel_weight * simpson((qdd**2).sum(axis=1), t),
        final_q_error=float(np.abs(q[-1] - case.qf).max()),
        final_qd_error=float(np.abs(qd[-1] - case.qdf).max()),
        start_q_error=float(np.abs(q[0] - case.q0).max()),
        start_qd_error=float(np.abs(qd[0] - case.qd0).max()),
        violation=violation,
        relative_violation=relative,
        worst_kind=worst if relative[worst] > 0 else "",
        worst_relative=relative[worst],
        peak_torque=np.abs(tau).max(axis=0).tolist(),
        points=len(t),
    )


def evaluate(
    case: Case, trajectory: Callable[[np.ndarray, int], np.ndarray], points: int = DEFAULT_POINTS
) -> Evaluation:
    """Judge a trajectory given as a callable ``trajectory(t, order) -> (N, n)``, order 0..2.

    ``planner.Result.trajectory`` is such a callable; so are the peers' reconstructions.
    """
    t = grid(case, points)
    return evaluate_samples(case, t, trajectory(t, 0), trajectory(t, 1), trajectory(t, 2))
