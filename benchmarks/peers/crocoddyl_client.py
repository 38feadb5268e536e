"""Our side of Peer B: write the case for the Crocoddyl subprocess, read its plan back, judge it.

Crocoddyl runs in benchmarks/.venv-peers (see crocoddyl_fddp.py for why). Its answer
is a state trajectory xs at the knots and piecewise-constant torques us. Two readings:

- :func:`state_path` (the one in the table): its planned motion, a quintic on each
  interval through the knot positions, velocities and accelerations (ABA of the knot
  state under that interval's torque), judged like every other plan: torques by RNEA
  along the path. Ours and the collocation peer are judged the same way, on their
  planned motions.
- :func:`simulate` (reported beside it): its torques replayed open loop, zero-order
  hold, on Pinocchio's ABA with fine RK4 steps. Where the arm's open-loop dynamics
  amplify the RK4(dt) error of Crocoddyl's own rollout, this ends far from the goal.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from benchmarks.common.evaluate import Case, Evaluation, evaluate, evaluate_samples, grid, torques

SCRIPT = Path(__file__).with_name("crocoddyl_fddp.py")
VENV_PYTHON = Path(__file__).resolve().parents[1] / ".venv-peers" / "bin" / "python"
DEFAULT_INTERVALS = 100
# Costs are scaled so that the cubic guess costs 1 (as our solver scales its own), then:
TERMINAL_WEIGHT = 1e5  # final-state penalty: ~1e-6 rad left on Example 1 at no extra iterations
BARRIER_WEIGHT = 1e3  # position/velocity-limit penalty


def peers_python() -> Path | None:
    """The interpreter of the Crocoddyl venv (CROCODDYL_PYTHON overrides), or None if absent."""
    path = Path(os.environ.get("CROCODDYL_PYTHON", VENV_PYTHON))
    return path if path.is_file() else None


def _model_spec(robot) -> dict:
    source = robot.source or robot.name
    if source == "two-link":
        from robots import two_link_urdf

        return {"urdf_xml": two_link_urdf()}
    path = Path(source)
    if path.suffix.lower() == ".urdf" and path.is_file():
        return {"urdf_xml": path.read_text()}
    return {"example_robot_data": source}


def _state(robot, q: np.ndarray, qd: np.ndarray) -> list[float]:
    return np.concatenate([robot.configuration(np.asarray(q, float))[0], qd]).tolist()


def make_input(
    case: Case,
    guess,
    intervals: int = DEFAULT_INTERVALS,
    terminal_weight: float = TERMINAL_WEIGHT,
    integrator: str = "rk4",
    repeats: int = 5,
    maxiter: int = 1000,
    budget_s: float = np.inf,
    barrier_weight: float = BARRIER_WEIGHT,
) -> dict:
    """The JSON case: model, boundary states, costs, bounds, an initial guess from ``guess(t, order)``.

    Every cost weight is divided by the objective of the cubic guess (the shared
    evaluator's), so that the guess costs about 1 whatever the robot: the terminal and
    barrier weights then mean the same on a two-link arm and a 32-link chain.
    """
    robot = case.robot
    scale = 1.0 / max(evaluate(case, guess, 201).objective, 1e-12)
    t = np.linspace(case.t0, case.tf, intervals + 1)
    q, qd, qdd = (np.asarray(guess(t, k)) for k in range(3))
    us = torques(robot, q[:-1], qd[:-1], qdd[:-1])
    rng = np.random.default_rng(1)
    cq, cv, ca_ = (rng.uniform(-1.0, 1.0, (3, robot.n)) for _ in range(3))
    check_tau = torques(robot, cq, cv, ca_)

    def bound(values) -> list[float | None]:
        return [float(v) if np.isfinite(v) else None for v in values]

    return {
        "model": _model_spec(robot),
        "joints": list(robot.joints),
        "reference": np.asarray(robot.locked_configuration).tolist(),
        "x0": _state(robot, case.q0, case.qd0),
        "xf": _state(robot, case.qf, case.qdf),
        "tf": case.tf - case.t0,
        "intervals": intervals,
        "cost_scale": scale,
        "weights": (scale * case.weights).tolist(),
        "accel_weight": scale * float(case.accel_weight),
        "torque_limit": bound(case.torque_limit),
        "state_lower": bound(np.concatenate([case.lower, -case.velocity_limit])),
        "state_upper": bound(np.concatenate([case.upper, case.velocity_limit])),
        "barrier_weight": float(barrier_weight),
        "nthreads": 1,
        "budget_s": float(budget_s) if np.isfinite(budget_s) else 1e30,
        "terminal_weight": float(terminal_weight),
        "integrator": integrator,
        "maxiter": maxiter,
        "repeats": repeats,
        "xs_init": [_state(robot, a, b) for a, b in zip(q, qd, strict=True)],
        "us_init": us.tolist(),
        "check": {
            "q": robot.configuration(cq).tolist(),
            "v": cv.tolist(),
            "a": ca_.tolist(),
            "tau": check_tau.tolist(),
        },
    }


def run(payload: dict, timeout_s: float = 600.0) -> dict:
    """Run the Crocoddyl script on ``payload`` in the peers venv; its JSON answer."""
    python = peers_python()
    if python is None:
        raise FileNotFoundError(f"no Crocoddyl venv at {VENV_PYTHON} (make bench builds it)")
    env = {**os.environ, "PYTHONPATH": ""}
    proc = subprocess.run(
        [str(python), str(SCRIPT)],
        input=json.dumps(payload),
        capture_output=True,
        text=True,
        timeout=timeout_s,
        env=env,
        check=False,
    )
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-5:]
        raise RuntimeError("crocoddyl subprocess failed:\n" + "\n".join(tail))
    return json.loads(proc.stdout)


def simulate(case: Case, us: np.ndarray, points: int) -> tuple[np.ndarray, ...]:
    """(t, q, qd, qdd, tau) on the evaluation grid from piecewise-constant torques ``us`` (N, n).

    RK4 with (points - 1) / N steps per torque interval, on Pinocchio's ABA; at a
    knot the new torque applies (right-continuous), at tf the last one.
    """
    robot, model = case.robot, case.robot.model
    data = model.createData()
    us = np.asarray(us, dtype=float)
    N = len(us)
    if (points - 1) % N:
        raise ValueError(f"points - 1 = {points - 1} must be a multiple of the {N} torque intervals")
    sub = (points - 1) // N
    t = grid(case, points)
    h = (case.tf - case.t0) / (points - 1)

    def accel(q, qd, tau):
        return pin.aba(model, data, robot.configuration(q)[0], qd, tau).copy()

    q, qd = np.empty((points, case.n)), np.empty((points, case.n))
    q[0], qd[0] = case.q0, case.qd0
    for j in range(points - 1):
        tau = us[min(j // sub, N - 1)]
        x, v = q[j], qd[j]
        k1v, k1a = v, accel(x, v, tau)
        k2v, k2a = v + h / 2 * k1a, accel(x + h / 2 * k1v, v + h / 2 * k1a, tau)
        k3v, k3a = v + h / 2 * k2a, accel(x + h / 2 * k2v, v + h / 2 * k2a, tau)
        k4v, k4a = v + h * k3a, accel(x + h * k3v, v + h * k3a, tau)
        q[j + 1] = x + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qd[j + 1] = v + h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a)
    applied = np.array([us[min(j // sub, N - 1)] for j in range(points)])
    qdd = np.array([accel(q[j], qd[j], applied[j]) for j in range(points)])
    return t, q, qd, qdd, applied


def replay(case: Case, answer: dict, points: int) -> tuple[Evaluation, float]:
    """Shared evaluation of the torques replayed open loop, and RNEA's |tau - applied| [N m] as a check."""
    t, q, qd, qdd, applied = simulate(case, np.asarray(answer["us"]), points)
    tau = torques(case.robot, q, qd, qdd)
    return evaluate_samples(case, t, q, qd, qdd, tau), float(np.abs(tau - applied).max())


def knot_states(case: Case, answer: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Knot positions q (N+1, n) [rad] and velocities qd, and each interval's end accelerations.

    Returns (q, qd, a_start, a_end): a_start[k] = ABA(q_k, qd_k, u_k) and a_end[k] =
    ABA(q_k+1, qd_k+1, u_k), the accelerations at both ends of interval k under its torque.
    """
    robot, model = case.robot, case.robot.model
    data = model.createData()
    xs, us = np.asarray(answer["xs"], dtype=float), np.asarray(answer["us"], dtype=float)
    config, qd = xs[:, : model.nq], xs[:, model.nq :]
    q = np.unwrap(robot.angles(config), axis=0)  # continuous joints: no 2 pi jumps
    a_start = np.array([pin.aba(model, data, config[k], qd[k], us[k]).copy() for k in range(len(us))])
    a_end = np.array([pin.aba(model, data, config[k + 1], qd[k + 1], us[k]).copy() for k in range(len(us))])
    return q, qd, a_start, a_end


def state_path(case: Case, answer: dict):
    """Crocoddyl's planned motion as a callable (t, order) -> (len(t), n), order 0..2.

    On each interval the quintic through (q, qd, qdd) at both knots, the accelerations
    being the ones its torque gives there (:func:`knot_states`): C1 at the knots, with
    the acceleration jumps of piecewise-constant torques.
    """
    q, qd, a0, a1 = knot_states(case, answer)
    N = len(a0)
    h = (case.tf - case.t0) / N
    p0, p1, v0, v1 = q[:-1], q[1:], qd[:-1], qd[1:]
    dp = p1 - p0 - v0 * h - a0 * h**2 / 2  # what the cubic-and-up terms must add at s = h
    dv, da = v1 - v0 - a0 * h, a1 - a0
    c = [
        p0,
        v0,
        a0 / 2,
        (10 * dp - 4 * dv * h + da * h**2 / 2) / h**3,
        (-15 * dp + 7 * dv * h - da * h**2) / h**4,
        (6 * dp - 3 * dv * h + da * h**2 / 2) / h**5,
    ]

    def evaluate_path(t, order: int = 0) -> np.ndarray:
        if order not in (0, 1, 2):
            raise ValueError(f"order must be 0, 1 or 2, got {order}")
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.floor((t - case.t0) / h + 1e-9).astype(int), 0, N - 1)  # a knot starts its interval
        s = (np.clip(t, case.t0, case.tf) - case.t0 - k * h)[:, None]
        out = np.zeros((len(t), q.shape[1]))
        for j in range(order, 6):
            factor = float(np.prod(np.arange(j - order + 1, j + 1)))  # d^order/ds^order of s^j
            out += factor * c[j][k] * s ** (j - order)
        return out

    return evaluate_path


def evaluate_answer(case: Case, answer: dict, points: int) -> tuple[Evaluation, Evaluation, float]:
    """(planned motion's evaluation, open-loop replay's evaluation, replay's RNEA consistency [N m])."""
    planned = evaluate(case, state_path(case, answer), points)
    replayed, consistency = replay(case, answer, points)
    return planned, replayed, consistency


def own_final_error(case: Case, answer: dict) -> float:
    """max |x_N - x_f| of Crocoddyl's own rollout, in the configuration's coordinates."""
    xf = np.concatenate([case.robot.configuration(case.qf)[0], case.qdf])
    return float(np.abs(np.asarray(answer["xs"][-1]) - xf).max())


if __name__ == "__main__":  # python -m benchmarks.peers.crocoddyl_client: is the venv there?
    print(peers_python() or "no Crocoddyl venv", file=sys.stderr)
