"""Module-level user cost functions: what worker processes can import (tests of starts with them)."""

import numpy as np


def speed_squared(t, q, qd, qdd, tau):
    """sum_j qd_j^2 at every sample [rad^2/s^2]."""
    return np.sum(qd**2, axis=1)
