"""Inverse dynamics over trajectory samples with Pinocchio's RNEA and its derivatives.

All functions take joint angles (N, n) and reuse one ``pinocchio.Data`` created by
the caller, so the model/data split is respected and nothing is allocated per sample
beyond the outputs.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot


def inverse_dynamics(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, pool=None
) -> np.ndarray:
    """Joint torques tau (N, n) [N m] that realise the samples q, qd, qdd (each (N, n)).

    With ``pool`` (a ``pinocchio.ModelPool``, see :func:`model_pool`) all samples go to
    Pinocchio in one call on one thread (same numbers as the loop, 10-20x faster).
    """
    model = robot.model
    config = robot.configuration(q)
    if pool is not None:
        out = pin.rneaInParallel(1, pool, config.T.copy(order="F"), qd.T.copy(order="F"),
                                 qdd.T.copy(order="F"))  # fmt: skip
        return np.asarray(out).reshape(qd.shape[1], qd.shape[0]).T.copy()  # (n, N); 1-d if n = 1
    tau = np.empty_like(qd)
    for j in range(q.shape[0]):
        tau[j] = pin.rnea(model, data, config[j], qd[j], qdd[j])
    return tau


def model_pool(robot: Robot):
    """A one-model pool for :func:`inverse_dynamics`, or None if Pinocchio has no batch RNEA."""
    if not (hasattr(pin, "ModelPool") and hasattr(pin, "rneaInParallel")):
        return None
    try:
        return pin.ModelPool(robot.model, 1)
    except Exception:  # built without the parallel module
        return None


def inverse_dynamics_derivatives(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Torques and their partial derivatives at each sample.

    Returns ``tau`` (N, n) and ``dtau_dq``, ``dtau_dqd``, ``mass`` (each (N, n, n)),
    where ``mass`` = dtau/dqdd is the joint-space inertia matrix. For continuous
    joints the derivative is taken with respect to the joint angle (Pinocchio's
    tangent space), which is exactly the planner's coordinate. The three are views
    of :func:`inverse_dynamics_partials`' array.
    """
    tau, partials = inverse_dynamics_partials(robot, data, q, qd, qdd)
    return tau, partials[..., 0], partials[..., 1], partials[..., 2]


def inverse_dynamics_partials(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``tau`` (N, n) and the partials (N, n, n, 3): dtau/dq, dtau/dqd and the mass matrix, last axis.

    Stacked as Pinocchio fills them, so the chain rule through the basis is one batched
    product without a copy (32 links: the stack of three (N, n, n) arrays took 1.8 ms).
    """
    model = robot.model
    config = robot.configuration(q)
    N, n = qd.shape
    tau = np.empty((N, n))
    partials = np.empty((N, n, n, 3))
    dq, dv, mass = partials[..., 0], partials[..., 1], partials[..., 2]
    # Views on data's own buffers: each call overwrites them in place, so reading
    # them is a plain copy (fetching data.tau anew per sample costs more than RNEA).
    rnea_derivatives = pin.computeRNEADerivatives
    rnea_derivatives(model, data, config[0], qd[0], qdd[0])  # sizes the buffers
    views = data.tau, data.dtau_dq, data.dtau_dv, data.M
    for j in range(N):
        rnea_derivatives(model, data, config[j], qd[j], qdd[j])
        tau[j], dq[j], dv[j], mass[j] = views
    # Some Pinocchio versions fill only the upper triangle of M: mirror it.
    rows, cols = _strict_lower(n)
    mass[:, rows, cols] = mass[:, cols, rows]
    return tau, partials


@lru_cache(maxsize=64)
def _strict_lower(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices of the strict lower triangle of an n x n matrix (cached: read-only)."""
    rows, cols = np.tril_indices(n, -1)
    rows.flags.writeable = cols.flags.writeable = False
    return rows, cols


def simpson_weights(samples: int) -> np.ndarray:
    """Composite Simpson weights on ``samples`` (odd, >= 3) equally spaced points in [0, 1]."""
    if samples < 3 or samples % 2 == 0:
        raise ValueError(f"Simpson's rule needs an odd number of samples >= 3, got {samples}")
    w = np.ones(samples)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return w / (3.0 * (samples - 1))
