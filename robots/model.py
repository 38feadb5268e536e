"""A robot ready for planning: a reduced Pinocchio model of the planned joints."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError
from robots.geometry import GeometrySource, reduced_geometry

# Joints left out by default: not part of an arm motion. Grippers, fingers and hands (tiago's 38 hand
# joints), and a mobile base's wheels, casters and suspension (tiago_dual: 84 of its 101 1-dof joints).
EXCLUDED_WORDS = ("gripper", "finger", "thumb", "hand", "wheel", "caster", "suspension")
EXCLUDED_BY_DEFAULT = re.compile("|".join(EXCLUDED_WORDS), re.IGNORECASE)
# Pinocchio's 1-dof sliding joints (a planar or free-flyer joint is never a planned joint).
PRISMATIC_JOINTS = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"})
# A URDF bound this large (or non-finite) is no bound at all.
NO_LIMIT = 1e10


def _limit_or_inf(value: float) -> float:
    """A URDF limit of 0, missing or huge means no limit: return +inf for it."""
    return np.inf if (not np.isfinite(value) or value <= 0 or value >= NO_LIMIT) else value


@dataclass(frozen=True)
class Robot:
    """Planned joints of a robot, as a reduced Pinocchio model plus its limits.

    Joint coordinates are angles [rad] (or displacements [m] for prismatic joints),
    one per planned joint; :meth:`configuration` maps them to Pinocchio
    configurations, which differ for continuous joints (nq = 2: cos, sin).
    Limits are +-inf where the URDF gives none (0 or missing).
    """

    name: str
    model: pin.Model
    full_model: pin.Model
    joints: tuple[str, ...]
    locked_configuration: np.ndarray
    geometry: GeometrySource | None = field(default=None, repr=False, compare=False)
    source: str | None = None
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    velocity_limit: np.ndarray = field(init=False)
    effort_limit: np.ndarray = field(init=False)
    prismatic: np.ndarray = field(init=False)  # per joint: True if it slides (values in [m], not [rad])
    _idx_q: np.ndarray = field(init=False, repr=False)
    _continuous: np.ndarray = field(init=False, repr=False)
    _reordered: bool = field(init=False, repr=False)
    _gather: tuple = field(init=False, repr=False)  # integer indices of configuration(), built once
    _geometries: dict = field(init=False, repr=False, compare=False)  # kind -> reduced model, on first use

    def __post_init__(self) -> None:
        model = self.model
        idx_q, continuous, lower, upper, vel, eff, sliding = [], [], [], [], [], [], []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            sliding.append(joint.shortname() in PRISMATIC_JOINTS)
            idx_q.append(joint.idx_q)
            idx_v = joint.idx_v
            is_continuous = joint.nq == 2
            continuous.append(is_continuous)
            if is_continuous:
                lo, hi = -np.inf, np.inf
            else:
                lo = float(model.lowerPositionLimit[joint.idx_q])
                hi = float(model.upperPositionLimit[joint.idx_q])
                if (lo == 0 and hi == 0) or not (np.isfinite(lo) and np.isfinite(hi)):
                    lo, hi = -np.inf, np.inf
                lo = -np.inf if lo <= -NO_LIMIT else lo
                hi = np.inf if hi >= NO_LIMIT else hi
            lower.append(lo)
            upper.append(hi)
            vel.append(_limit_or_inf(float(model.velocityLimit[idx_v])))
            eff.append(_limit_or_inf(float(model.effortLimit[idx_v])))
        set_ = object.__setattr__
        set_(self, "_idx_q", np.array(idx_q, dtype=int))
        set_(self, "_continuous", np.array(continuous, dtype=bool))
        set_(self, "_reordered", bool(np.any(np.diff(idx_q) < 0)))
        plain, cont = np.flatnonzero(~self._continuous), np.flatnonzero(self._continuous)
        set_(self, "_gather", (plain, self._idx_q[plain], cont, self._idx_q[cont], self._idx_q[cont] + 1))
        set_(self, "lower", np.array(lower))
        set_(self, "upper", np.array(upper))
        set_(self, "velocity_limit", np.array(vel))
        set_(self, "effort_limit", np.array(eff))
        set_(self, "prismatic", np.array(sliding, dtype=bool))
        set_(self, "_geometries", {})

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """The planned joints' visual geometry (meshes read on first use: :mod:`robots.geometry`)."""
        return self._geometry("visual")

    @property
    def collision_model(self) -> pin.GeometryModel | None:
        """The planned joints' collision geometry (read on first use), None if the URDF has none."""
        return self._geometry("collision")

    def _geometry(self, kind: str) -> pin.GeometryModel | None:
        if kind not in self._geometries:
            geom = None if self.geometry is None else self.geometry.build(self.full_model, kind)
            if geom is not None:  # the full model's: carried to the planned joints as the model was
                names = [self.full_model.names[j] for j in range(1, self.full_model.njoints)]
                locked = [self.full_model.getJointId(n) for n in names if n not in self.joints]
                geom = reduced_geometry(self.full_model, geom, locked, self.locked_configuration)
            self._geometries[kind] = geom
        return self._geometries[kind]

    @property
    def n(self) -> int:
        """Number of planned joints."""
        return self.model.nv

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configurations (N, nq) of the reduced model from joint angles (N, n)."""
        q = np.atleast_2d(q)
        plain, at_plain, cont, at_cos, at_sin = self._gather
        if not cont.size:
            return q[:, np.argsort(self._idx_q)] if self._reordered else q.copy()
        out = np.empty((q.shape[0], self.model.nq))
        if plain.size:
            out[:, at_plain] = q[:, plain]
        angles = q[:, cont] if plain.size else q  # every joint continuous: cont is 0..n-1
        out[:, at_cos] = np.cos(angles)
        out[:, at_sin] = np.sin(angles)
        return out

    def angles(self, configuration: np.ndarray) -> np.ndarray:
        """Joint angles (N, n) from reduced-model configurations (N, nq)."""
        c = np.atleast_2d(configuration)
        out = c[:, self._idx_q].copy()
        cont = self._continuous
        out[:, cont] = np.arctan2(c[:, self._idx_q[cont] + 1], c[:, self._idx_q[cont]])
        return out

    def full_configuration(self, q: np.ndarray) -> np.ndarray:
        """Configurations (N, nq_full) of the full model: planned joints set, others locked."""
        q = np.atleast_2d(q)
        reduced = self.configuration(q)
        out = np.tile(self.locked_configuration, (q.shape[0], 1))
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            src = self.model.joints[jid]
            dst = self.full_model.joints[self.full_model.getJointId(name)]
            out[:, dst.idx_q : dst.idx_q + dst.nq] = reduced[:, src.idx_q : src.idx_q + src.nq]
        return out

    def check_within_limits(self, q: np.ndarray, what: str) -> None:
        """Raise InvalidInputError if joint values q (n,) leave the position limits."""
        q = np.asarray(q, dtype=float)
        for i, name in enumerate(self.joints):
            if not (self.lower[i] - 1e-12 <= q[i] <= self.upper[i] + 1e-12):
                raise InvalidInputError(
                    f"{what}[{i}] = {q[i]:.6g} for joint '{name}' is outside its limits "
                    f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]"
                )

    @property
    def floating_base(self) -> bool:
        """True when the full model hangs from a free-flyer or planar root joint (legged, mobile)."""
        model = self.full_model
        return any(
            model.parents[j] == 0
            and model.joints[j].shortname() in ("JointModelFreeFlyer", "JointModelPlanar")
            for j in range(1, model.njoints)
        )

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Joint torques tau (N, n) [N m] that realise the samples q, qd, qdd (each (N, n)), by RNEA."""
        q, qd, qdd = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (q, qd, qdd))
        model, data = self.model, self.model.createData()
        config = self.configuration(q)
        return np.array([pin.rnea(model, data, config[j], qd[j], qdd[j]) for j in range(q.shape[0])])

    def frame_id(self, frame: str) -> int:
        """Index of a frame of the reduced model; InvalidInputError naming some frames if absent."""
        model = self.model
        if not isinstance(frame, str) or not model.existFrame(frame):
            names = [f.name for f in model.frames if f.type == pin.FrameType.BODY][-6:]
            raise InvalidInputError(
                f"robot '{self.name}' has no frame {frame!r}; its link frames end with: {', '.join(names)}"
            )
        return int(model.getFrameId(frame))


def plannable_joints(model: pin.Model) -> list[str]:
    """Names of the joints planned by default: 1-dof joints but those EXCLUDED_BY_DEFAULT names."""
    names = []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        name = model.names[jid]
        if joint.nv == 1 and joint.nq in (1, 2) and not EXCLUDED_BY_DEFAULT.search(name):
            names.append(name)
    return names


def _refuse_mimic(name: str, joints: list[str], mimic: dict[str, str]) -> None:
    """InvalidInputError if a planned joint is a mimic joint or the joint one follows."""
    for follower, leader in mimic.items():
        if follower in joints or leader in joints:
            role = (
                f"joint '{follower}' of robot '{name}' mimics joint '{leader}'"
                if follower in joints
                else f"joint '{leader}' of robot '{name}' drives mimic joint '{follower}'"
            )
            raise InvalidInputError(
                f"{role} (URDF <mimic>); mimic joints cannot be planned: "
                f"choose joints without '{follower}' and '{leader}' (--joints)"
            )


def reduce(
    name: str,
    model: pin.Model,
    geometry: GeometrySource | None,
    joints: list[str] | None,
    reference: np.ndarray,
    source: str | None,
    mimic: dict[str, str] | None = None,
) -> Robot:
    """Lock every joint but ``joints`` (default: :func:`plannable_joints`) at ``reference``.

    ``mimic`` maps each URDF mimic joint to the joint it follows; planning either is refused
    (the planner would move them independently).
    """
    available = [model.names[j] for j in range(1, model.njoints)]
    if joints is None:
        joints = plannable_joints(model)
    else:
        joints = list(joints)
        for j in joints:
            if j not in available:
                raise InvalidInputError(
                    f"unknown joint '{j}' for robot '{name}'; its joints are: " + ", ".join(available)
                )
            joint = model.joints[model.getJointId(j)]
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise InvalidInputError(
                    f"joint '{j}' of robot '{name}' has {joint.nv} velocity dofs; "
                    "only 1-dof joints (revolute, prismatic, continuous) can be planned"
                )
        if len(set(joints)) != len(joints):
            raise InvalidInputError(f"joints listed twice in {joints}")
    if not joints:
        movable = [n for n in available if model.joints[model.getJointId(n)].nv == 1]
        if not movable:
            raise InvalidInputError(f"robot '{name}' has no 1-dof joint to plan")
        raise InvalidInputError(
            f"robot '{name}' has no joint to plan by default (joints named {', '.join(EXCLUDED_WORDS)} "
            f"are left out): name them (joints=[...], CLI --joints) from: {', '.join(movable)}"
        )
    _refuse_mimic(name, joints, mimic or {})
    lock = [model.getJointId(n) for n in available if n not in joints]
    reduced = pin.buildReducedModel(model, lock, reference) if lock else model.copy()
    order = [reduced.names[j] for j in range(1, reduced.njoints)]
    if order != joints:
        raise InvalidInputError(
            f"list the joints in the model's order: {', '.join(order)} (got {', '.join(joints)})"
        )
    return Robot(
        name=name,
        model=reduced,
        full_model=model,
        joints=tuple(joints),
        locked_configuration=np.asarray(reference, dtype=float).copy(),
        geometry=geometry,
        source=source,
    )
