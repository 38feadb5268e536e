"""Inverse dynamics over trajectory samples with Pinocchio's RNEA and its derivatives.

All functions take joint angles (N, n) and reuse one ``pinocchio.Data`` created by
the caller, so the model/data split is respected and nothing is allocated per sample
beyond the outputs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot


def inverse_dynamics(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> np.ndarray:
    """Joint torques tau (N, n) [N m] that realise the samples q, qd, qdd (each (N, n))."""
    model = robot.model
    config = robot.configuration(q)
    tau = np.empty_like(qd)
    for j in range(q.shape[0]):
        tau[j] = pin.rnea(model, data, config[j], qd[j], qdd[j])
    return tau


def inverse_dynamics_derivatives(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Torques and their partial derivatives at each sample.

    Returns ``tau`` (N, n) and ``dtau_dq``, ``dtau_dqd``, ``mass`` (each (N, n, n)),
    where ``mass`` = dtau/dqdd is the joint-space inertia matrix. For continuous
    joints the derivative is taken with respect to the joint angle (Pinocchio's
    tangent space), which is exactly the planner's coordinate.
    """
    model = robot.model
    config = robot.configuration(q)
    N, n = qd.shape
    tau = np.empty((N, n))
    dq = np.empty((N, n, n))
    dv = np.empty((N, n, n))
    mass = np.empty((N, n, n))
    # Views on data's own buffers: each call overwrites them in place, so reading
    # them is a plain copy (fetching data.tau anew per sample costs more than RNEA).
    tau_view = data.tau
    rnea_derivatives = pin.computeRNEADerivatives
    for j in range(N):
        dq[j], dv[j], mass[j] = rnea_derivatives(model, data, config[j], qd[j], qdd[j])
        tau[j] = tau_view
    # Some Pinocchio versions fill only the upper triangle of M: mirror it.
    lower = np.tril_indices(n, -1)
    mass[:, lower[0], lower[1]] = mass[:, lower[1], lower[0]]
    return tau, dq, dv, mass


def simpson_weights(samples: int) -> np.ndarray:
    """Composite Simpson weights on ``samples`` (odd, >= 3) equally spaced points in [0, 1]."""
    if samples < 3 or samples % 2 == 0:
        raise ValueError(f"Simpson's rule needs an odd number of samples >= 3, got {samples}")
    w = np.ones(samples)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return w / (3.0 * (samples - 1))
