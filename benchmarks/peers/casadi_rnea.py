"""Recursive Newton-Euler inverse dynamics as a CasADi function, read off a Pinocchio model.

The PyPI ``pin`` wheel has no ``pinocchio.casadi`` (the CasADi bindings are not built
into it), so this module writes RNEA symbolically from the model's own data: joint
placements, joint axes, link inertias, armature and gravity, for fixed-base models
whose joints are 1-dof revolute (bounded or continuous, any axis) or prismatic.
That covers the two-link arm, the ur5, the panda (fingers locked) and the planar
chains. :func:`check` compares it with ``pinocchio.rnea`` at random states.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_kind(joint) -> tuple[str, np.ndarray]:
    """('revolute' | 'prismatic', unit axis) of a 1-dof Pinocchio joint model."""
    name = joint.shortname()
    for prefix, kind in (
        ("JointModelRUB", "revolute"),
        ("JointModelR", "revolute"),
        ("JointModelP", "prismatic"),
    ):
        rest = name[len(prefix) :]
        if name.startswith(prefix) and rest in AXES:
            return kind, np.array(AXES[rest])
    if name in ("JointModelRevoluteUnaligned", "JointModelRevoluteUnboundedUnaligned"):
        return "revolute", np.asarray(joint.extract().axis, dtype=float).reshape(3)
    if name == "JointModelPrismaticUnaligned":
        return "prismatic", np.asarray(joint.extract().axis, dtype=float).reshape(3)
    raise NotImplementedError(f"symbolic RNEA: joint type {name} is not supported")


def _rotation(axis: np.ndarray, angle) -> ca.SX:
    """Rodrigues' rotation matrix about the unit ``axis`` by the symbolic ``angle``."""
    k = ca.DM(axis)
    K = ca.skew(k)
    return ca.DM.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


def rnea_function(model: pin.Model, name: str = "rnea") -> ca.Function:
    """CasADi Function tau = RNEA(q, qd, qdd) for the joint angles q of ``model`` (nv = n).

    q holds one angle (or displacement) per joint, in velocity order: a continuous
    joint's angle, not its (cos, sin) configuration.
    """
    n = model.nv
    q, qd, qdd = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd"))
    g = np.asarray(model.gravity.linear, dtype=float)
    rot, pos, lin_v, ang_v, lin_a, ang_a, force, torque, S = {}, {}, {}, {}, {}, {}, {}, {}, {}
    for i in range(1, model.njoints):
        joint = model.joints[i]
        if joint.nv != 1:
            raise NotImplementedError(f"symbolic RNEA: joint {model.names[i]} has nv = {joint.nv}")
        k = joint.idx_v
        kind, axis = _joint_kind(joint)
        placement = model.jointPlacements[i]
        Rp, pp = ca.DM(placement.rotation), ca.DM(placement.translation)
        if kind == "revolute":
            R, p = Rp @ _rotation(axis, q[k]), pp
            s_lin, s_ang = ca.DM.zeros(3), ca.DM(axis)
        else:
            R, p = Rp, pp + Rp @ ca.DM(axis) * q[k]
            s_lin, s_ang = ca.DM(axis), ca.DM.zeros(3)
        rot[i], pos[i], S[i] = R, p, k
        parent = model.parents[i]
        if parent == 0:  # fixed base: v = 0, a = -g (gravity as a base acceleration)
            pv, pw, pa, paw = ca.DM.zeros(3), ca.DM.zeros(3), ca.DM(-g), ca.DM.zeros(3)
        else:
            pv, pw, pa, paw = lin_v[parent], ang_v[parent], lin_a[parent], ang_a[parent]
        Rt = R.T
        # motion in the parent frame -> this joint's frame: w' = R^T w, v' = R^T (v - p x w)
        w = Rt @ pw + s_ang * qd[k]
        v = Rt @ (pv - ca.cross(p, pw)) + s_lin * qd[k]
        aw0, al0 = Rt @ paw, Rt @ (pa - ca.cross(p, paw))
        sv_l, sv_a = s_lin * qd[k], s_ang * qd[k]
        # a = X a_parent + S qdd + v x (S qd)
        aw = aw0 + s_ang * qdd[k] + ca.cross(w, sv_a)
        al = al0 + s_lin * qdd[k] + ca.cross(w, sv_l) + ca.cross(v, sv_a)
        lin_v[i], ang_v[i], lin_a[i], ang_a[i] = v, w, al, aw
        inertia = model.inertias[i]
        m, c, Ic = float(inertia.mass), ca.DM(inertia.lever), ca.DM(inertia.inertia)

        # f = I a + v x* (I v), spatial inertia about the joint origin with COM lever c
        def apply(lin, ang, m=m, c=c, Ic=Ic):
            f = m * (lin - ca.cross(c, ang))
            return f, Ic @ ang + ca.cross(c, f)

        fa, na = apply(al, aw)
        hv, hw = apply(v, w)
        force[i] = fa + ca.cross(w, hv)
        torque[i] = na + ca.cross(w, hw) + ca.cross(v, hv)
    tau = [None] * n
    armature = np.asarray(model.armature, dtype=float)
    for i in range(model.njoints - 1, 0, -1):
        joint = model.joints[i]
        kind, axis = _joint_kind(joint)
        k = S[i]
        ax = ca.DM(axis)
        tau[k] = (ca.dot(ax, torque[i]) if kind == "revolute" else ca.dot(ax, force[i])) + armature[k] * qdd[
            k
        ]
        parent = model.parents[i]
        if parent > 0:  # force in this frame -> parent frame: f' = R f, n' = R n + p x (R f)
            Rf = rot[i] @ force[i]
            force[parent] = force[parent] + Rf
            torque[parent] = torque[parent] + rot[i] @ torque[i] + ca.cross(pos[i], Rf)
    return ca.Function(name, [q, qd, qdd], [ca.vertcat(*tau)], ["q", "qd", "qdd"], ["tau"])


def check(robot, function: ca.Function | None = None, trials: int = 5, seed: int = 0) -> float:
    """Largest |tau_casadi - pinocchio.rnea| [N m] over random states of ``robot`` (a robots.Robot)."""
    function = rnea_function(robot.model) if function is None else function
    rng = np.random.default_rng(seed)
    model, data = robot.model, robot.model.createData()
    worst = 0.0
    for _ in range(trials):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, robot.n) for _ in range(3))
        ref = pin.rnea(model, data, robot.configuration(q)[0], qd, qdd)
        got = np.asarray(function(q, qd, qdd)).reshape(-1)
        worst = max(worst, float(np.abs(got - ref).max()))
    return worst
