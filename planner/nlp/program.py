"""From a Problem to a nonlinear program: decision vector <-> trajectory, and samples.

Decision vector layout (joint-major, then time):

    x = [z_0, ..., z_{n-1}, tf?],  z_i = [qdd0_i?, qddf_i?, qf_i?, a_i1..a_iK, b_i1..b_iK]

where ``?`` marks entries present only when free: boundary accelerations unless
fixed, the final configuration qf for an end-effector goal (it fills row 3 of the
coefficient vector y, see :mod:`planner.model.basis`), the final time if free. For a fixed
final time the samples of q, qd, qdd, qddd are affine in x (the basis matrices are
kept), and the tf column of every Jacobian is differentiated analytically, so no
finite differences are used.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from planner.dynamics.inverse import (
    inverse_dynamics,
    inverse_dynamics_partials,
    model_pool,
    simpson_weights,
)
from planner.dynamics.kinematics import IKResult, inverse_kinematics
from planner.model.basis import (
    CHECK_ORDER,
    MAX_ORDER,
    Trajectory,
    basis_stack,
    uniform_basis_stack,
)
from planner.model.problem import Problem

QUANTITIES = ("q", "qd", "qdd", "qddd")
UNIFORM_GRIDS = ("samples", "dense")  # equally spaced on [0, 1]: their bases are shared


def event_instants(problem: Problem) -> np.ndarray:
    """Normalised instants at which equality constraints are evaluated (sorted, unique)."""
    T = problem.tf - problem.t0
    s = [(v.time - problem.t0) / T for v in problem.via_points]
    if problem.goal is not None:
        s.append(1.0)
    return np.unique(np.asarray(s, dtype=float))


@dataclass(frozen=True)
class Samples:
    """Trajectory, torques and (optionally) their Jacobians at normalised times ``s``.

    Values are (N, n); Jacobians ``d<name>`` are (N, n, nx) with respect to the
    decision vector, or None when derivatives were not requested.
    """

    s: np.ndarray
    t: np.ndarray
    duration: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    tau: np.ndarray | None
    dq: np.ndarray | None = None
    dqd: np.ndarray | None = None
    dqdd: np.ndarray | None = None
    dqddd: np.ndarray | None = None
    dtau: np.ndarray | None = None

    def value(self, name: str) -> np.ndarray:
        """Samples of ``q``, ``qd``, ``qdd``, ``qddd`` or ``tau``."""
        value = getattr(self, name)
        if value is None:
            raise ValueError(f"samples were evaluated without {name}")
        return value

    def jacobian(self, name: str) -> np.ndarray:
        """Jacobian (N, n, nx) of ``value(name)``."""
        jac = getattr(self, "d" + name)
        if jac is None:
            raise ValueError("samples were evaluated without derivatives")
        return jac


class NLP:
    """The nonlinear program of a Problem: evaluates samples and Jacobians at x.

    Creates one ``pinocchio.Data`` and the basis matrices once; every evaluation
    reuses them. Grids: ``"samples"`` (cost quadrature and constraints),
    ``"constraints"`` (the samples plus ``extra_s``, points added where a dense check
    found a violation), ``"dense"`` (the check grid, ``check_factor`` x finer) and
    ``"events"`` (the instants of the goal and via points, if any).
    """

    def __init__(self, problem: Problem, extra_s: np.ndarray = (), _parent: NLP | None = None) -> None:
        self.problem = problem
        p = problem
        self.n = p.n
        self.fourier_terms = p.terms  # K, called "terms" on the Problem
        self.free_qdd0 = p.qdd0 is None
        self.free_qddf = p.qddf is None
        self.free_time = p.free_time
        self.free_final = p.free_final
        self.nz = int(self.free_qdd0) + int(self.free_qddf) + int(self.free_final) + 2 * p.terms
        self.nx = self.n * self.nz + int(self.free_time)
        self.data = p.robot.model.createData()
        self._pool = model_pool(p.robot)
        self.weights = simpson_weights(p.samples)
        self.grid = np.linspace(0.0, 1.0, p.samples)
        self.dense_grid = np.linspace(0.0, 1.0, (p.samples - 1) * p.check_factor + 1)
        extra = np.asarray(extra_s, dtype=float).ravel()
        self.extra_s = np.setdiff1d(np.unique(np.clip(extra, 0.0, 1.0)), self.grid) if extra.size else extra
        self._grids = {"samples": self.grid, "dense": self.dense_grid}
        if self.extra_s.size:
            self._grids["constraints"] = np.union1d(self.grid, self.extra_s)
        self.event_s = event_instants(p)
        if self.event_s.size:
            self._grids["events"] = self.event_s
        # Basis matrices per grid, built on first use (the dense grid's only for the check);
        # an NLP with more points shares its parent's fixed grids.
        self._bases: dict[str, list[np.ndarray]] = {}
        if _parent is not None:
            self._bases.update({k: v for k, v in _parent._bases.items() if k != "constraints"})
        # Where the samples sit in the "constraints" grid (see on_samples).
        self._sample_rows = np.searchsorted(self._grids.get("constraints", self.grid), self.grid)
        # Rows of the coefficient vector y that the free variables of one joint fill.
        rows = ([2] if self.free_qdd0 else []) + ([5] if self.free_qddf else [])
        self._accel_rows = rows
        rows = rows + ([3] if self.free_final else [])
        self._z_rows = np.array(rows + list(range(6, 6 + 2 * p.terms)), dtype=int)
        self._cache: dict[str, tuple[bytes, bytes, Samples]] = {}  # grid: x, columns, samples
        # What does not depend on x at a fixed final time, per grid (see _kinematic_jacobians).
        self._constant: dict[tuple, list[np.ndarray]] = {}
        self._ik: IKResult | None = None if _parent is None else _parent._ik
        self._dense_weights: np.ndarray | None = None
        # The last check grid's samples, keyed by (x, dynamics, constraints): see solvers.certify.
        self.check_memo: tuple[tuple, Samples] | None = None

    def with_extra_points(self, s: np.ndarray) -> NLP:
        """The same NLP with constraints also enforced at normalised times ``s``."""
        return NLP(self.problem, np.concatenate([self.extra_s, np.asarray(s, dtype=float)]), _parent=self)

    def on_samples(self, smp: Samples) -> Samples:
        """The sample-grid rows of ``smp``, evaluated on the "constraints" grid (which holds them).

        One evaluation on the constraints grid then serves the cost and the rows alike.
        """
        if len(smp.s) == len(self.grid):
            return smp
        rows = self._sample_rows
        return Samples(*(v[rows] if isinstance(v, np.ndarray) else v for v in
                         (getattr(smp, f.name) for f in fields(Samples))))  # fmt: skip

    # -- decision vector -------------------------------------------------------
    def bounds(self) -> list[tuple[float | None, float | None]]:
        """Simple bounds on x: only the final time is bounded."""
        b: list[tuple[float | None, float | None]] = [(None, None)] * (self.n * self.nz)
        if self.free_time:
            lo, hi = self.problem.tf_range
            b.append((lo, None if not np.isfinite(hi) else hi))
        return b

    def tf(self, x: np.ndarray) -> float:
        """Final time [s] encoded by x."""
        return float(x[-1]) if self.free_time else float(self.problem.tf)

    def trajectory(self, x: np.ndarray) -> Trajectory:
        """The closed-form trajectory encoded by x."""
        p = self.problem
        z = np.asarray(x[: self.n * self.nz]).reshape(self.n, self.nz)
        col = 0
        qdd0 = p.qdd0 if not self.free_qdd0 else z[:, col]
        col += int(self.free_qdd0)
        qddf = p.qddf if not self.free_qddf else z[:, col]
        col += int(self.free_qddf)
        qf = p.qf if not self.free_final else z[:, col]
        col += int(self.free_final)
        K = self.fourier_terms
        a, b = z[:, col : col + K], z[:, col + K : col + 2 * K]
        return Trajectory(p.t0, self.tf(x), p.q0, p.qd0, qdd0, qf, p.qdf, qddf, a, b)

    def coefficients(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Duration T [s] and coefficient matrix Y (6 + 2K, n) of x: ``trajectory(x)``'s, without the object.

        The evaluations' hot path (the same numbers: each entry is one product or a copy).
        """
        p = self.problem
        T = self.tf(x) - p.t0
        Y = np.empty((6 + 2 * self.fourier_terms, self.n))
        Y[0], Y[1], Y[3], Y[4] = p.q0, T * p.qd0, p.qf if p.qf is not None else 0.0, T * p.qdf
        if not self.free_qdd0:
            Y[2] = T**2 * p.qdd0
        if not self.free_qddf:
            Y[5] = T**2 * p.qddf
        Y[self._z_rows] = np.asarray(x[: self.n * self.nz]).reshape(self.n, self.nz).T
        if self._accel_rows:
            Y[self._accel_rows] *= T**2
        return float(T), Y

    def pack(self, traj: Trajectory) -> np.ndarray:
        """Decision vector of a trajectory with this problem's boundary states."""
        parts = []
        if self.free_qdd0:
            parts.append(traj.qdd0[:, None])
        if self.free_qddf:
            parts.append(traj.qddf[:, None])
        if self.free_final:
            parts.append(np.asarray(traj.qf)[:, None])
        parts += [np.asarray(traj.a).reshape(self.n, -1), np.asarray(traj.b).reshape(self.n, -1)]
        x = np.hstack(parts).reshape(-1)
        return np.append(x, traj.tf) if self.free_time else x

    def final_configuration_guess(self) -> IKResult:
        """Inverse kinematics of the goal: the initial guess of a free final configuration.

        Starts from ``qf`` if given, else the preferred ``posture``, else ``q0``, so
        the motion found is near the posture the user had in mind. Computed once.
        """
        if self._ik is None:
            p = self.problem
            seed = next(v for v in (p.qf, p.posture, p.q0) if v is not None)
            g = p.goal
            self._ik = inverse_kinematics(p.robot, g.frame, g.position, g.rotation, seed)
        return self._ik

    def initial_guess(self) -> np.ndarray:
        """The cubic-polynomial trajectory (paper's initial guess) as a decision vector.

        For an end-effector goal the cubic ends at the inverse-kinematics solution.
        """
        p = self.problem
        qf = self.final_configuration_guess().q if self.free_final else p.qf
        cubic = Trajectory.cubic(p.t0, p.tf, p.q0, qf, p.qd0, p.qdf, p.terms)
        if not self.free_qdd0 or not self.free_qddf:
            # Fixed accelerations replace the cubic's own; the quintic absorbs them.
            cubic = Trajectory(
                cubic.t0, cubic.tf, cubic.q0, cubic.qd0,
                cubic.qdd0 if self.free_qdd0 else p.qdd0,
                cubic.qf, cubic.qdf,
                cubic.qddf if self.free_qddf else p.qddf,
                cubic.a, cubic.b,
            )  # fmt: skip
        return self.pack(cubic)

    # -- evaluation --------------------------------------------------------------
    def evaluate(
        self, x: np.ndarray, derivatives: bool = True, grid: str = "samples", dynamics: bool = True,
        columns: np.ndarray | None = None,
    ) -> Samples:  # fmt: skip
        """Samples of the trajectory (and torques if ``dynamics``) at x.

        Jacobians are included if ``derivatives``: with respect to x, or with ``columns`` C
        to u, each joint's free variables C u (sqp's whitening, planner.nlp.coordinates; tf's
        column stays), C applied to the free maps before any product. The last evaluation on
        each grid is cached, so the cost and every constraint at the same x share one RNEA
        sweep; kinematic-only constraints skip RNEA altogether.
        """
        if grid == "constraints" and grid not in self._grids:
            grid = "samples"
        x = np.asarray(x, dtype=float)
        key, basis = x.tobytes(), b"" if columns is None else np.asarray(columns, dtype=float).tobytes()
        cached = self._cache.get(grid)
        if cached is not None and cached[0] == key:
            smp = cached[2]
            jacobians = smp.dq is not None and cached[1] == basis
            if (jacobians or not derivatives) and (smp.tau is not None or not dynamics):
                return smp
        out = self._evaluate(x, derivatives, grid, dynamics, columns, basis)
        self._cache[grid] = (key, basis, out)
        return out

    def _evaluate(
        self, x: np.ndarray, derivatives: bool, grid: str, dynamics: bool, columns: np.ndarray | None,
        basis: bytes,
    ) -> Samples:  # fmt: skip
        p, robot = self.problem, self.problem.robot
        bases = self._grid_bases(grid)
        s = self._grids[grid]
        T, Y = self.coefficients(x)  # (6 + 2K, n)
        values = [bases[m] @ Y / T**m for m in range(MAX_ORDER + 1)]
        t = p.t0 + T * s
        if not derivatives:
            tau = inverse_dynamics(robot, self.data, *values[:3], pool=self._pool) if dynamics else None
            return Samples(s, t, T, *values, tau)
        N, n = values[0].shape
        D = self._free_maps(grid, bases, T, columns, basis)  # per order, (N, nz): the same for every joint
        jacs = self._kinematic_jacobians(grid, D, N, n, T, basis)
        if self.free_time:
            dY = np.zeros_like(Y)  # dY/dT at fixed free variables
            traj = self.trajectory(x)
            dY[1], dY[4] = traj.qd0, traj.qdf
            dY[2], dY[5] = 2 * T * traj.qdd0, 2 * T * traj.qddf
            dT = [bases[m] @ dY / T**m - m * values[m] / T for m in range(MAX_ORDER + 1)]
            jacs = [np.concatenate([j, d[:, :, None]], axis=2) for j, d in zip(jacs, dT)]
        if not dynamics:
            return Samples(s, t, T, *values, None, *jacs, None)
        tau, stacked = inverse_dynamics_partials(robot, self.data, *values[:3])
        # dtau/dx of joint l's variable k is column l of each partial times D[k]: per sample, one
        # (n n x 3) @ (3 x nz) product of the stacked partials and free maps (not (n x n) @ (n x n nz)
        # products of block-sparse Jacobians; 5x faster at n = 32 than writing strided columns).
        partials = stacked.reshape(N, n * n, 3)
        maps = np.stack(D[:3], axis=1)  # (N, 3, nz)
        dtau = np.matmul(partials, maps).reshape(N, n, n * self.nz)
        if self.free_time:  # sum_a partial_a @ dT_a, per sample
            last = np.einsum("jrla,ajl->jr", stacked, np.stack(dT[:3]))[:, :, None]
            dtau = np.concatenate([dtau, last], axis=2)
        return Samples(s, t, T, *values, tau, *jacs, dtau)

    def free_variable_basis(self, order: int, grid: str = "samples") -> np.ndarray:
        """d^order q_i / dt^order (N, nz) on ``grid`` per free variable of joint i, at the problem's tf."""
        grid, T = (grid if grid in self._grids else "samples"), float(self.problem.tf - self.problem.t0)
        return self._free_maps(grid, self._grid_bases(grid), T)[order]

    def _grid_bases(self, grid: str) -> list[np.ndarray]:
        """The basis matrices of every order on ``grid``, built on first use."""
        bases = self._bases.get(grid)
        if bases is None:
            s, orders = self._grids[grid], MAX_ORDER + 1
            if grid in UNIFORM_GRIDS:  # linspace(0, 1, N): shared by every NLP (see uniform_basis_stack)
                bases = list(self.uniform_basis(grid)[:orders])
            else:
                bases = basis_stack(s, self.fourier_terms, orders)
            self._bases[grid] = bases
        return bases

    def uniform_basis(self, grid: str) -> tuple[np.ndarray, ...]:
        """Basis matrices of orders 0..CHECK_ORDER on the "samples" or "dense" grid (read-only, shared)."""
        return uniform_basis_stack(self._grids[grid].size, self.fourier_terms, CHECK_ORDER + 1)

    def _free_maps(
        self, grid: str, bases: list, T: float, columns: np.ndarray | None = None, basis: bytes = b""
    ) -> list[np.ndarray]:
        """bases[m] @ E / T^m (@ ``columns``) per order: E maps one joint's free variables z_i to its
        column y_i. Constant at a fixed final time, so kept per grid and ``basis`` (columns' bytes)."""
        key = ("maps", grid, basis)
        if not self.free_time and key in self._constant:
            return self._constant[key]
        E = np.zeros((6 + 2 * self.fourier_terms, self.nz))
        E[self._z_rows, np.arange(self.nz)] = 1.0
        E[self._accel_rows, np.arange(len(self._accel_rows))] = T**2
        out = [bases[m] @ E / T**m for m in range(MAX_ORDER + 1)]
        if columns is not None:
            out = [d @ columns for d in out]
        if not self.free_time:
            self._constant[key] = out
        return out

    def _kinematic_jacobians(self, grid: str, D: list, N: int, n: int, T: float, basis: bytes) -> list:
        """d(q, qd, qdd, qddd)/dz per order, (N, n, n nz), block-diagonal over the joints; at a
        fixed final time independent of x: built once per grid and ``basis`` (of D), read-only."""
        key = ("jacobians", grid, basis)
        if not self.free_time and key in self._constant:
            return self._constant[key]
        eye = np.eye(n)
        out = [np.einsum("jk,il->jilk", d, eye).reshape(N, n, n * self.nz) for d in D]
        if not self.free_time:
            for j in out:
                j.setflags(write=False)
            self._constant[key] = out
        return out

    def evaluate_at(
        self, x: np.ndarray, s: np.ndarray, dynamics: bool = True, orders: int = MAX_ORDER + 1
    ) -> Samples:
        """Samples (no Jacobians, not cached) at arbitrary normalised times ``s`` in [0, 1].

        ``orders`` derivatives are evaluated (4: q, qd, qdd, qddd; fewer leave the others None,
        at least q, qd, qdd when ``dynamics`` asks for torques). Serves the certification's
        search for each constraint's worst value between dense-grid points (new instants each call).
        """
        p = self.problem
        s = np.asarray(s, dtype=float).ravel()
        T, Y = self.coefficients(np.asarray(x, dtype=float))
        orders = max(orders, 3) if dynamics else max(orders, 1)
        values = [b @ Y / T**m for m, b in enumerate(basis_stack(s, self.fourier_terms, orders))]
        values += [None] * (MAX_ORDER + 1 - orders)
        tau = inverse_dynamics(p.robot, self.data, *values[:3], pool=self._pool) if dynamics else None
        return Samples(s, p.t0 + T * s, T, *values, tau)

    def integrate(self, integrand: np.ndarray, duration: float) -> float:
        """Composite Simpson integral over [t0, tf] of samples (N,) on the sample or dense grid.

        The grid is told by the number of values: the sample grid's weights for
        ``samples`` values, the dense grid's for as many as it has points.
        """
        integrand = np.asarray(integrand, dtype=float)
        if integrand.shape[0] == self.weights.size:
            return float(duration * self.weights @ integrand)
        if integrand.shape[0] == self.dense_grid.size:
            if self._dense_weights is None:
                self._dense_weights = simpson_weights(self.dense_grid.size)
            return float(duration * self._dense_weights @ integrand)
        raise ValueError(
            f"cannot integrate {integrand.shape[0]} values: the sample grid has {self.weights.size} "
            f"points, the dense grid {self.dense_grid.size}"
        )
