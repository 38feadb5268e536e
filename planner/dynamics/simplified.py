"""Simplified inverse dynamics: the full Pinocchio model with chosen effects neglected.

The joint torques of the full model split into five parts (paper section 5, "Controller
Design"; eqs. 15-16 for the two-link arm), each computed with Pinocchio for any n:

    tau = diag(M) qdd                     inertia   (M = crba)
        + (M - diag(M)) qdd               coupling  (off-diagonal inertia M_ij qdd_j, i != j)
        + sum_j c_j(q) qd_j^2             centrifugal: rnea(q, qd_j e_j, 0) - g(q), summed over j
        + C(q, qd) qd - centrifugal       coriolis  (cross terms qd_j qd_k, j != k)
        + g(q)                            gravity   (computeGeneralizedGravity)

where C(q, qd) qd = nonLinearEffects(q, qd) - g(q). The velocity terms are a quadratic
form in qd, so the RNEA with one joint velocity at a time gives exactly the qd_j^2
(centrifugal) part and the remainder is exactly the j != k (Coriolis) part.

A :class:`SimplifiedDynamics` drops any combination of ``EFFECTS`` and gives torques
and their exact partial derivatives (from ``computeRNEADerivatives`` and
``computeGeneralizedGravityDerivatives``), which the model-mismatch optimisation needs
for its sensitivity equations.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot

EFFECTS = ("coriolis", "centrifugal", "gravity", "coupling")
COMPONENTS = ("inertia", "coupling", "centrifugal", "coriolis", "gravity")


def parse_neglect(neglect: str | Iterable[str] | None) -> frozenset[str]:
    """Effects to neglect from a comma-separated string or an iterable of names.

    Raises InvalidInputError naming an unknown effect and the allowed ones.
    """
    if neglect is None:
        return frozenset()
    names = neglect.split(",") if isinstance(neglect, str) else list(neglect)
    out = set()
    for raw in names:
        if not isinstance(raw, str):
            raise InvalidInputError(
                f"effect names must be strings, got {raw!r}; allowed: {', '.join(EFFECTS)}"
            )
        name = raw.strip().lower()
        if not name:
            continue
        if name not in EFFECTS:
            raise InvalidInputError(
                f"unknown effect '{raw.strip()}' to neglect; allowed: {', '.join(EFFECTS)}"
            )
        out.add(name)
    return frozenset(out)


def describe(neglect: Iterable[str]) -> str:
    """Human label of a simplified model, e.g. 'neglecting coriolis and centrifugal'."""
    names = [e for e in EFFECTS if e in set(neglect)]
    if not names:
        return "full model"
    return "neglecting " + (names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1])


@dataclass(frozen=True)
class TorqueComponents:
    """The five parts of the full model's torques at N samples, each (N, n) [N m].

    ``total()`` is the full inverse dynamics (RNEA) torque.
    """

    inertia: np.ndarray
    coupling: np.ndarray
    centrifugal: np.ndarray
    coriolis: np.ndarray
    gravity: np.ndarray

    def total(self) -> np.ndarray:
        """Sum of all parts: the full model's torque (N, n) [N m]."""
        return self.inertia + self.coupling + self.centrifugal + self.coriolis + self.gravity


def _sym(upper: np.ndarray) -> np.ndarray:
    """Symmetric copy of a matrix from the upper triangle Pinocchio guarantees (crba, RNEA dtau/da)."""
    out = np.array(upper)
    lower = np.tril_indices(out.shape[0], -1)
    out[lower] = out.T[lower]
    return out


def _rows(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, ...]:
    q, qd, qdd = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (q, qd, qdd))
    if not (q.shape == qd.shape == qdd.shape):
        raise InvalidInputError(
            f"q, qd, qdd must have one shape (N, n), got {q.shape}, {qd.shape}, {qdd.shape}"
        )
    return q, qd, qdd


def torque_components(
    robot: Robot, data: pin.Data, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> TorqueComponents:
    """Split the full model's torques at samples q, qd, qdd (each (N, n)) into its five parts."""
    q, qd, qdd = _rows(q, qd, qdd)
    model = robot.model
    config = robot.configuration(q)
    N, n = qd.shape
    gravity = np.empty((N, n))
    velocity = np.empty((N, n))
    centrifugal = np.zeros((N, n))
    mass = np.empty((N, n, n))
    single = np.zeros(n)
    zero = np.zeros(n)
    for k in range(N):
        c = config[k]
        gravity[k] = pin.computeGeneralizedGravity(model, data, c)
        velocity[k] = pin.nonLinearEffects(model, data, c, qd[k]) - gravity[k]
        mass[k] = _sym(pin.crba(model, data, c))
        for j in range(n):
            single[:] = 0.0
            single[j] = qd[k, j]
            centrifugal[k] += pin.rnea(model, data, c, single, zero) - gravity[k]
    diag = np.diagonal(mass, axis1=1, axis2=2)  # (N, n)
    inertia = diag * qdd
    coupling = np.einsum("kij,kj->ki", mass, qdd) - inertia
    return TorqueComponents(inertia, coupling, centrifugal, velocity - centrifugal, gravity)


class SimplifiedDynamics:
    """Inverse dynamics of ``robot`` with the effects in ``neglect`` left out.

    Creates one ``pinocchio.Data`` and reuses it for every call. With nothing
    neglected it is the full RNEA. Joint angles [rad], rates [rad/s], accelerations
    [rad/s^2], torques [N m]; samples are rows of (N, n) arrays.
    """

    def __init__(self, robot: Robot, neglect: str | Iterable[str] | None = ()) -> None:
        self.robot = robot
        self.neglect = parse_neglect(neglect)
        self.data = robot.model.createData()

    @property
    def label(self) -> str:
        """E.g. 'neglecting coriolis' or 'full model'."""
        return describe(self.neglect)

    def components(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> TorqueComponents:
        """The five parts of the full model's torques (see :func:`torque_components`)."""
        return torque_components(self.robot, self.data, q, qd, qdd)

    def torques(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Simplified-model torques (N, n) [N m]: full RNEA minus the neglected parts."""
        q, qd, qdd = _rows(q, qd, qdd)
        return self._evaluate(q, qd, qdd, derivatives=False)[0]

    def derivatives(
        self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Simplified torques (N, n) and their exact partials dtau/dq, dtau/dqd, dtau/dqdd (N, n, n).

        Derivatives are with respect to joint angles (Pinocchio's tangent space), the
        planner's coordinates also for continuous joints.
        """
        q, qd, qdd = _rows(q, qd, qdd)
        return self._evaluate(q, qd, qdd, derivatives=True)

    # -- implementation ------------------------------------------------------------
    def _evaluate(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, derivatives: bool):
        model, data, neg = self.robot.model, self.data, self.neglect
        config = self.robot.configuration(q)
        N, n = qd.shape
        tau = np.empty((N, n))
        dq = np.empty((N, n, n)) if derivatives else None
        dv = np.empty((N, n, n)) if derivatives else None
        da = np.empty((N, n, n)) if derivatives else None
        zero = np.zeros(n)
        for k in range(N):
            c, v, a = config[k], qd[k], qdd[k]
            if derivatives:
                # Returned matrices are views into data: copy before the next call.
                t_dq, t_dv, t_da = (np.array(m) for m in pin.computeRNEADerivatives(model, data, c, v, a))
                tau[k] = data.tau
                dq[k], dv[k], da[k] = t_dq, t_dv, _sym(t_da)
            else:
                tau[k] = pin.rnea(model, data, c, v, a)
            if not neg:
                continue
            value, p_q, p_v, p_a = self._neglected(c, v, a, zero, derivatives)
            tau[k] -= value
            if derivatives:
                dq[k] -= p_q
                dv[k] -= p_v
                da[k] -= p_a
        return tau, dq, dv, da

    def _neglected(self, c: np.ndarray, v: np.ndarray, a: np.ndarray, zero: np.ndarray, derivatives: bool):
        """Sum of the neglected parts at one sample, and its partials (or None)."""
        model, data, neg = self.robot.model, self.data, self.neglect
        n = v.size
        value = np.zeros(n)
        p_q = np.zeros((n, n)) if derivatives else None
        p_v = np.zeros((n, n)) if derivatives else None
        p_a = np.zeros((n, n)) if derivatives else None
        g = np.array(pin.computeGeneralizedGravity(model, data, c))
        dg = np.array(pin.computeGeneralizedGravityDerivatives(model, data, c)) if derivatives else None

        def rnea(vel: np.ndarray, acc: np.ndarray, mass: bool = False):
            """rnea(c, vel, acc) - g and its partials dq, dv (copies), and M if ``mass``."""
            if not derivatives:
                return pin.rnea(model, data, c, vel, acc) - g, None, None, None
            r_q, r_v, r_a = pin.computeRNEADerivatives(model, data, c, vel, acc)
            return np.array(data.tau) - g, r_q - dg, np.array(r_v), _sym(r_a) if mass else None

        if "gravity" in neg:
            value += g
            if derivatives:
                p_q += dg
        if "coriolis" in neg or "centrifugal" in neg:
            # Centrifugal part: one joint velocity at a time, qd_j^2 terms only.
            cf = np.zeros(n)
            cf_q = np.zeros((n, n)) if derivatives else None
            cf_v = np.zeros((n, n)) if derivatives else None
            single = np.zeros(n)
            if not ("coriolis" in neg and "centrifugal" in neg):
                for j in range(n):
                    single[:] = 0.0
                    single[j] = v[j]
                    r, r_q, r_v, _ = rnea(single, zero)
                    cf += r
                    if derivatives:
                        cf_q += r_q
                        cf_v[:, j] = r_v[:, j]
            if "coriolis" in neg and "centrifugal" in neg:
                r, r_q, r_v, _ = rnea(v, zero)  # all velocity terms C(q, qd) qd
                value += r
                if derivatives:
                    p_q += r_q
                    p_v += r_v
            elif "centrifugal" in neg:
                value += cf
                if derivatives:
                    p_q += cf_q
                    p_v += cf_v
            else:  # coriolis = all velocity terms - centrifugal
                r, r_q, r_v, _ = rnea(v, zero)
                value += r - cf
                if derivatives:
                    p_q += r_q - cf_q
                    p_v += r_v - cf_v
        if "coupling" in neg:
            # Off-diagonal inertia: M(q) qdd - diag(M(q)) qdd.
            r, r_q, _, mass = rnea(zero, a, mass=True) if derivatives else (None, None, None, None)
            if not derivatives:
                mass = _sym(pin.crba(model, data, c))
                r = mass @ a
            diag = np.diag(mass)
            value += r - diag * a
            if derivatives:
                # d(M_ii qdd_i)/dq = qdd_i * row i of d(M e_i)/dq, from RNEA with qdd = e_i.
                d_diag = np.zeros((n, n))
                unit = np.zeros(n)
                for i in range(n):
                    if a[i] == 0.0:
                        continue
                    unit[:] = 0.0
                    unit[i] = 1.0
                    _, u_q, _, _ = rnea(zero, unit)
                    d_diag[i] = a[i] * u_q[i]
                p_q += r_q - d_diag
                p_a += mass - np.diag(diag)
        return value, p_q, p_v, p_a
