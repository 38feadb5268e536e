"""Seeded start/goal pairs inside a robot's joint limits: the benchmarks' random moves (and the tests' cases).

q0 uniform within the joint limits less 10 % of their span at each end (+-pi where a
joint has none), qf = q0 + a uniform step of at most 1 rad per joint, clipped likewise.
"""

from __future__ import annotations

import numpy as np

import robots


def random_moves(robot: robots.Robot, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (q0, qf) pairs [rad] drawn from ``numpy.random.default_rng(seed)``."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    lo, hi = lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)
    out = []
    for _ in range(count):
        q0 = rng.uniform(lo, hi)
        out.append((q0, np.clip(q0 + rng.uniform(-1.0, 1.0, size=q0.size), lo, hi)))
    return out
