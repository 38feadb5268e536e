"""Canonical constraint problems on real robots, shared by the constraint tests and the benchmark.

Each case is a short, moderate motion (tf about 1 s, K = 2, 31 samples) chosen so that
the constraint it is about is ACTIVE at the optimum: the unconstrained plan violates
it. Effort-only costs are degenerate for near-inertialess wrist joints (they wander),
so every 6-7 dof case adds a small acceleration regulariser (``accel_weight``); the
value is the smallest that keeps that robot's wrist motions bounded (a few rad/s).
"""

from __future__ import annotations

import numpy as np

UR5_Q0 = [-0.6, -1.2, 1.4, -1.8, -1.57, 0.0]
UR5_QF = [0.6, -1.0, 1.2, -1.6, -1.4, 0.3]
UR5_PAN_QF = [0.6, -1.2, 1.4, -1.8, -1.57, 0.0]  # the same posture, turned about the base
KINOVA_Q0 = [0.0, 2.9, 1.3, -2.0, 1.4, 0.0]
KINOVA_QF = [0.5, 3.1, 1.6, -1.5, 1.7, 0.5]
PANDA_Q0 = [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]
PANDA_QF = [0.5, -0.2, 0.2, -1.6, 0.2, 1.8, 0.5]
Z1_Q0 = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0]
Z1_QF = [0.8, 1.5, -1.6, 0.4, 0.3, 0.5]

# robot, q0, qf, Problem keyword arguments shared by the constrained and unconstrained plans.
LIMIT_CASES = {
    "torque_limits": ("ur5", UR5_Q0, UR5_QF, dict(tf=1.0, accel_weight=1e-3)),
    "velocity_limits": ("kinova", KINOVA_Q0, KINOVA_QF, dict(tf=1.0, accel_weight=0.1)),
    "acceleration_limits": ("panda", PANDA_Q0, PANDA_QF, dict(tf=1.0, accel_weight=1.0)),
    "jerk_limits": ("z1", Z1_Q0, Z1_QF, dict(tf=1.0, accel_weight=0.1)),
}
# Problem field and sampled quantity (time-derivative order; None = torque) of each kind.
LIMIT_FIELDS = {
    "torque_limits": ("torque_limits", None),
    "velocity_limits": ("velocity_limits", 1),
    "acceleration_limits": ("accel_limits", 2),
    "jerk_limits": ("jerk_limits", 3),
}
SAMPLES = 31
TERMS = 2

# The ur5 turning about its base (velocity limits active) past a sphere at its elbow's
# unconstrained path: the elbow passes right through it.
OBSTACLE_SPHERE = dict(center=[0.011, 0.012, 0.514], radius=0.06)
OBSTACLE_CASE = ("ur5", UR5_Q0, UR5_PAN_QF, dict(tf=1.5, accel_weight=1e-3))


def fd_jacobian(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite differences of f (any array shape) at x; last axis is x's."""
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def dense_times(result, factor: int = 10) -> np.ndarray:
    """A grid ``factor`` x finer than the result's samples, for checks from the closed form [s]."""
    tr = result.trajectory
    return np.linspace(tr.t0, tr.tf, factor * (len(result.t) - 1) + 1)
