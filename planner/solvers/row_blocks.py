"""Row Jacobians of the SQP's inequality rows, kept in the form that is cheap to multiply.

The core (:mod:`planner.solvers.sqp_core`) and its subproblem only multiply the row
Jacobian by a step and read a few of its rows (the working set). These forms serve that:

- :class:`StackedRows`: each constraint's block, stacked without a copy.
- :class:`QuantityRows`: a bound on a per-joint quantity (torques) as that quantity's
  Jacobian (P, n, nx) and a joint and sign per column.
- :class:`JointRows`: a bound on one joint's position, rate, acceleration or jerk (a
  kinematic ``SampleBounds`` column) depends on that joint's variables only, through
  one basis row per point, the same for every joint. Kept as those basis rows (P, nz)
  and each column's joint and sign, J d is one (P, nz) @ (nz, n) product instead of a
  (P columns, nx) one, and nothing of size P x columns x nx is ever built. On talos (30
  joints, URDF limits, 1,500 points after certification) its position and velocity rows
  are 2 x 90,300 x 180 entries dense: 130 MB each, and 19 ms for a product of all its rows.
"""

from __future__ import annotations

import numpy as np


class JointRows:
    """Rows (P x C, nx) of C per-joint columns at P points, row p C + c: coef_c D[p] on joint_c's block.

    ``D`` (P, nz): d quantity / dz of one joint at each point (the same for every joint,
    in the solver's coordinates); ``joints`` (C,): each column's joint; ``coef`` (C,):
    each column's factor (its sign over its scale). The block of joint j is columns
    j nz .. (j + 1) nz of the nx; any further column (a free final time) is zero here,
    so only fixed-final-time bounds take this form.
    """

    def __init__(self, D: np.ndarray, joints: np.ndarray, coef: np.ndarray, nx: int) -> None:
        self.D = np.asarray(D, dtype=float)
        self.joints = np.asarray(joints, dtype=int)
        self.coef = np.asarray(coef, dtype=float)
        self.nz = self.D.shape[1]
        self.shape = (self.D.shape[0] * self.joints.size, int(nx))

    def __matmul__(self, d: np.ndarray) -> np.ndarray:
        n = (self.shape[1] // self.nz) if self.nz else 0
        Z = np.asarray(d, dtype=float)[: n * self.nz].reshape(n, self.nz)
        change = self.D @ Z.T  # (P, n): each joint's quantity moves by this
        return (change[:, self.joints] * self.coef[None, :]).ravel()

    def __getitem__(self, rows: np.ndarray) -> np.ndarray:
        """The rows ``rows`` (integer indices) as one dense array, in that order."""
        rows = np.asarray(rows, dtype=int)
        point, column = np.divmod(rows, self.joints.size)
        out = np.zeros((rows.size, self.shape[1]))
        at = self.joints[column][:, None] * self.nz + np.arange(self.nz)[None, :]
        out[np.arange(rows.size)[:, None], at] = self.coef[column][:, None] * self.D[point]
        return out


class QuantityRows:
    """Rows (P x C, nx) of C per-joint columns at P points, row p C + c: coef_c dQ[p, joint_c].

    ``dQ`` (P, n, nx): the Jacobian of a per-joint quantity (torques; any kinematic one
    with a free final time) at the points. A bound's rows pick one joint's row of it per
    column, so J d is dQ d (P n x nx) and a pick, not a gathered (P x C, nx) copy of it
    (two sides of every joint's torque limit: twice the entries, and the copy, each evaluation).
    """

    def __init__(self, dQ: np.ndarray, joints: np.ndarray, coef: np.ndarray) -> None:
        self.dQ = np.asarray(dQ, dtype=float)
        self.joints = np.asarray(joints, dtype=int)
        self.coef = np.asarray(coef, dtype=float)
        P, _, nx = self.dQ.shape
        self.shape = (P * self.joints.size, nx)

    def __matmul__(self, d: np.ndarray) -> np.ndarray:
        P, n, nx = self.dQ.shape
        change = (self.dQ.reshape(P * n, nx) @ np.asarray(d, dtype=float)).reshape(P, n)
        return (change[:, self.joints] * self.coef[None, :]).ravel()

    def __getitem__(self, rows: np.ndarray) -> np.ndarray:
        """The rows ``rows`` (integer indices) as one dense array, in that order."""
        point, column = np.divmod(np.asarray(rows, dtype=int), self.joints.size)
        return self.coef[column][:, None] * self.dQ[point, self.joints[column]]


class StackedRows:
    """A row Jacobian kept as the blocks of its constraints, stacked without being copied.

    The core only multiplies it by a vector and reads some of its rows; the blocks of
    rows affine in x are built once, so copying them into one array at every evaluation
    (6 MB on the README ur5 problem with its certification points) was the only work.
    A block is a dense (rows, nx) array, a :class:`JointRows` or a :class:`QuantityRows`.
    """

    def __init__(self, blocks: list) -> None:
        forms = (JointRows, QuantityRows)
        self.blocks = [b if isinstance(b, forms) else np.asarray(b, dtype=float) for b in blocks]
        self.offsets = np.cumsum([0] + [b.shape[0] for b in self.blocks])
        self.shape = (int(self.offsets[-1]), self.blocks[0].shape[1] if self.blocks else 0)

    def __matmul__(self, d: np.ndarray) -> np.ndarray:
        return np.concatenate([b @ d for b in self.blocks]) if self.blocks else np.zeros(0)

    def __getitem__(self, rows: np.ndarray) -> np.ndarray:
        """The rows ``rows`` (integer indices) as one array, in that order."""
        rows = np.asarray(rows, dtype=int)
        out = np.empty((rows.size, self.shape[1]))
        block = np.searchsorted(self.offsets, rows, side="right") - 1
        for k, b in enumerate(self.blocks):
            mine = block == k
            if mine.any():
                out[mine] = b[rows[mine] - self.offsets[k]]
        return out
