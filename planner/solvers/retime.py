"""Retiming: the same path at another duration, or at the shortest one the limits allow.

The closed form is theta(s) on normalised time s = (t - t0) / T, so a new duration T'
is an exact time scaling: the path's coefficients stay, velocities scale by r = T / T',
accelerations by r^2, jerks by r^3 (boundary velocities and accelerations too). The
torques are recomputed by RNEA: tau = M(q) qdd + C(q, qd) qd + g(q) scales as
tau(r) = g + r^2 (tau(1) - g), gravity does not scale.

``to_limits`` finds the largest speed factor r for which the velocity, acceleration,
jerk and torque limits hold on the dense check grid: each limit is monotone in r
(|r qd| <= L, |r^2 qdd| <= L, |r^3 qddd| <= L, |g + r^2 a| <= L with |g| <= L), so
the 1-D search has its answer in closed form at every grid point; the smallest
bound is the active limit, and the one dense-grid check then certifies the plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory
from planner.model.resolution import min_samples
from planner.model.units import margin_kind

LIMIT_FIELDS = ("torque_limits", "velocity_limits", "accel_limits", "jerk_limits")
KINDS = {"velocity_limits": ("qd", 1), "accel_limits": ("qdd", 2), "jerk_limits": ("qddd", 3)}
# Problem field -> the constraint's (and margin's) name
KIND_NAMES = {"torque_limits": "torque_limits", "velocity_limits": "velocity_limits",
              "accel_limits": "acceleration_limits", "jerk_limits": "jerk_limits"}  # fmt: skip
KIND_NAMES = {v: k for k, v in KIND_NAMES.items()}


def scaled(traj: Trajectory, duration: float) -> Trajectory:
    """The same path in ``duration`` [s]: boundary rates scale with r = T / duration."""
    r = traj.duration / duration
    return Trajectory(
        traj.t0, traj.t0 + duration, traj.q0, traj.qd0 * r, traj.qdd0 * r**2,
        traj.qf, traj.qdf * r, traj.qddf * r**2, traj.a, traj.b,
    )  # fmt: skip


@dataclass(frozen=True)
class SpeedBound:
    """The largest speed factor r a limit allows, and where it binds."""

    factor: float
    limit: str
    joint: str
    time: float  # [s] at the original timing

    def describe(self, r_to_t: float) -> str:
        return f"{self.limit} at joint {self.joint} (t = {self.time * r_to_t:.4g} s after t0)"


def speed_bounds(problem, dense, gravity: np.ndarray) -> list[SpeedBound]:
    """Per limit kind, the largest r meeting it on the dense samples ``dense`` (at r = 1)."""
    joints = problem.robot.joints
    out = []
    s_time = dense.t - dense.t[0]
    for name, (quantity, power) in KINDS.items():
        limit = getattr(problem, name)
        values = np.abs(getattr(dense, quantity))
        with np.errstate(divide="ignore"):
            bound = np.where(values > 0, (limit[None, :] / values) ** (1.0 / power), np.inf)
        out.append(_worst(bound, {"accel_limits": "acceleration_limits"}.get(name, name), joints, s_time))
    L = problem.torque_limits[None, :]
    g = gravity
    if np.any(np.abs(g) > L * (1 + 1e-12)):
        j, i = np.unravel_index(int(np.argmax(np.abs(g) - L)), g.shape)
        raise InvalidInputError(
            f"torque_limits: gravity alone needs {abs(g[j, i]):.4g} N m at joint {joints[i]}, above its "
            f"limit {L[0, i]:.4g} N m; no duration meets the torque limits"
        )
    a = dense.tau - g
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(a > 0, (L - g) / a, np.where(a < 0, (L + g) / -a, np.inf))
    out.append(_worst(np.sqrt(np.maximum(r2, 0.0)), "torque_limits", joints, s_time))
    return out


def _worst(bound: np.ndarray, name: str, joints, times) -> SpeedBound:
    k, i = np.unravel_index(int(np.argmin(bound)), bound.shape)
    return SpeedBound(float(bound[k, i]), name, joints[i], float(times[k]))


def limit_problem(result, robot, duration: float, limits: dict):
    """A Problem holding the retimed trajectory's boundary states and the limits to check."""
    from planner.model.problem import Problem

    traj = scaled(result.trajectory, duration)
    samples = int(result.extra.get("samples", len(result.t)))
    if samples < 3 or samples % 2 == 0:
        samples = 101
    samples = max(samples, min_samples(traj.fourier_terms))  # the K rule (planner.model.resolution)
    return Problem(
        robot, traj.q0, traj.qf, qd0=traj.qd0, qdf=traj.qdf,  # accelerations free: x carries them
        tf=traj.tf, t0=traj.t0, terms=traj.fourier_terms, samples=samples, position_limits=False, **limits,
    ), traj  # fmt: skip


def plan_limits(result, robot, overrides: dict | None = None) -> dict:
    """The limits the plan was made under (``extra["limits"]``), else the URDF's; ``overrides`` win."""
    saved = result.extra.get("limits") or {}
    limits = {k: True for k in ("torque_limits", "velocity_limits")}
    for key in LIMIT_FIELDS:
        if key in saved:
            value = saved[key]
            limits[key] = None if value is None else [np.inf if v is None else float(v) for v in value]
    limits.update(overrides or {})
    return limits


def retime(result, tf: float | None = None, to_limits: bool = False, robot=None, limits: dict | None = None):
    """The plan of ``result`` at final time ``tf`` [s], or at the shortest duration its limits allow.

    Returns a new Result: same path, scaled rates, torques by RNEA, margins of the rate
    limits from the dense check (path margins unchanged), ``extra["retimed"]`` saying
    from what. Status "success" when every checked limit holds on the dense grid.
    """
    import time as clock

    from planner.model.export import resolve_robot
    from planner.model.result import Result, Status
    from planner.nlp.assembly import problem_constraints
    from planner.nlp.extrema import check_points
    from planner.nlp.program import NLP
    from planner.solvers.certify import margins as dense_margins
    from planner.solvers.certify import violations

    if (tf is None) == (not to_limits):
        raise InvalidInputError("give a new final time tf or to_limits=True, not both and not neither")
    start = clock.perf_counter()
    robot = resolve_robot(result, robot)
    old = result.trajectory
    limits = plan_limits(result, robot, limits)
    record: dict = {"from_tf": old.tf, "from_duration": old.duration}
    if to_limits:
        problem, _ = limit_problem(result, robot, old.duration, limits)
        nlp = NLP(problem)
        x_old = nlp.pack(old)
        dense = nlp.evaluate(x_old, derivatives=False, grid="dense", dynamics=True)
        # the certified check also reads each limit's local worst instants between grid points
        between = check_points(nlp, x_old, problem_constraints(problem), dense)
        if between.size:  # time scaling keeps them where they are (in s)
            dense = nlp.evaluate_at(x_old, np.union1d(dense.s, between), dynamics=True)
        zeros = np.zeros_like(dense.qd)
        gravity = robot.inverse_dynamics(dense.q, zeros, zeros)
        bounds = speed_bounds(problem, dense, gravity)
        active = min(bounds, key=lambda b: b.factor)
        if not np.isfinite(active.factor):
            raise InvalidInputError(
                "no velocity, acceleration, jerk or torque limit bounds this plan: give limits "
                "(--velocity-limit, --torque-limit, ...) or a final time"
            )
        duration = old.duration / active.factor
        record.update(mode="to_limits", active_limit=active.limit, active_joint=active.joint,
                      active_time=active.time / active.factor)  # fmt: skip
    else:
        try:
            duration = float(tf) - old.t0
        except (TypeError, ValueError):
            raise InvalidInputError(f"tf must be a number of seconds, got {tf!r}") from None
        if not (np.isfinite(duration) and duration > 0):
            raise InvalidInputError(f"tf must be later than t0 = {old.t0:g} s, got {tf!r}")
        record["mode"] = "tf"
    record["speed_factor"] = old.duration / duration
    problem, traj = limit_problem(result, robot, duration, limits)
    nlp = NLP(problem)
    x = nlp.pack(traj)
    smp = nlp.evaluate(x, derivatives=False)
    dense = nlp.evaluate(x, derivatives=False, grid="dense", dynamics=True)
    constraints = problem_constraints(problem)
    margins = {k: v for k, v in result.margins.items() if margin_kind(k) not in KIND_NAMES}  # path ones stay
    margins.update(dense_margins(nlp, x, constraints))  # the one dense-grid check
    violated = [v.text for v in violations(nlp, x, constraints)]
    effort = nlp.integrate((smp.tau**2).sum(axis=1), smp.duration)
    extra = {k: v for k, v in result.extra.items() if k not in ("simulation", "retimed")}
    extra["retimed"] = record
    extra["limits"] = {k: getattr(problem, k) for k in LIMIT_FIELDS}
    extra["tolerances"] = {c.name: c.tolerance for c in constraints}
    message = f"retimed from tf = {old.tf:.6g} s to {traj.tf:.6g} s"
    if to_limits:
        message += f"; active limit: {active.describe(1 / active.factor)}"
    if violated:
        message += "; " + "; ".join(violated)
    return Result(
        robot=result.robot, joints=result.joints, trajectory=traj, cost=effort,
        initial_cost=result.initial_cost,
        success=not violated, status=Status.CONSTRAINT_VIOLATED if violated else Status.SUCCESS,
        message=message,
        method="retime", nit=0, nfev=0, solve_time_s=clock.perf_counter() - start, x=x,
        t=smp.t, q=smp.q, qd=smp.qd, qdd=smp.qdd, tau=smp.tau,
        cost_terms={"effort": effort}, margins=margins, extra=extra,
        cost_terms_unweighted={"effort": effort}, cost_weights={"effort": 1.0},
    )  # fmt: skip
