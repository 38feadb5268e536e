"""Plans with overlays for the plot and replay tests: real solves, a real simulation.

The simulated ("actual") motion is the open-loop response of a two-link arm whose second
link is 30 % heavier than planned, driven by the planned torques (forward dynamics with
Pinocchio's ABA, integrated by scipy), so planned and actual differ visibly, as in the
paper's Example 2.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

import robots
from planner import Problem, Result, solve
from planner.dynamics.inverse import inverse_dynamics

Q0_DEG, QF_DEG = (0.0, 30.0), (120.0, 60.0)  # the paper's Example 1
SIM_END_S = 1.2  # the actual motion runs on 0.2 s past the planned final time
OBSTACLES = [
    {"type": "sphere", "center": [0.2, 1.5, 0.0], "radius": 0.2},
    {"type": "box", "center": [1.5, 1.2, 0.0], "size": [0.3, 0.2, 0.4], "rpy": [0.0, 0.0, 0.5]},
    {"type": "capsule", "a": [-1.0, 0.5, 0.0], "b": [-0.6, 1.2, 0.3], "radius": 0.1},
]


def two_link_plan(**kwargs) -> Result:
    """The paper's Example 1, small: K = 2, 51 samples."""
    robot = robots.load("two-link")
    problem = Problem(robot, np.radians(Q0_DEG), np.radians(QF_DEG), terms=2, samples=51, **kwargs)
    return solve(problem)


def heavier_two_link(directory: Path) -> robots.Robot:
    """The two-link arm with a 1.3 kg second link, from a URDF file in ``directory``."""
    path = directory / "two_link_heavy.urdf"
    path.write_text(robots.two_link_urdf(masses_kg=(1.0, 1.3)))
    return robots.load(path)


def simulate_open_loop(plan: Result, actual: robots.Robot, end_s: float = SIM_END_S) -> dict:
    """extra["simulated"] of ``actual`` driven open-loop by the plan's torques (zero after tf)."""
    nominal = robots.load(plan.robot, joints=list(plan.joints))
    data_nominal, data_actual = nominal.model.createData(), actual.model.createData()
    traj, n = plan.trajectory, len(plan.joints)

    def torque(t: float) -> np.ndarray:
        if t > traj.tf:
            return np.zeros(n)
        q, qd, qdd = (traj(np.array([t]), m) for m in range(3))
        return inverse_dynamics(nominal, data_nominal, q, qd, qdd)[0]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, qd = x[:n], x[n:]
        config = actual.configuration(q[None])[0]
        return np.concatenate([qd, pin.aba(actual.model, data_actual, config, qd, torque(t))])

    t = np.linspace(traj.t0, end_s, 121)
    x0 = np.concatenate([traj.q0, traj.qd0])
    sol = solve_ivp(rhs, (traj.t0, end_s), x0, t_eval=t, rtol=1e-9, atol=1e-11, max_step=0.01)
    assert sol.success, sol.message
    return {"label": "actual", "t": sol.t, "q": sol.y[:n].T, "qd": sol.y[n:].T}


def with_overlays(plan: Result, simulated: dict) -> Result:
    """The plan with obstacles, a simulated motion and an explicit tool frame in extra."""
    extra = dict(plan.extra, obstacles=OBSTACLES, simulated=simulated, frame="tip")
    return replace(plan, extra=extra)


def tip_position(q: np.ndarray) -> np.ndarray:
    """Tip of the paper's arm (unit links) at joint angles q (2,) [rad]: planar forward kinematics."""
    return np.array([np.cos(q[0]) + np.cos(q[0] + q[1]), np.sin(q[0]) + np.sin(q[0] + q[1]), 0.0])
