"""The planning problem: a plain, validated, inspectable description of what to plan, and its file.

The problem file (``Problem.save`` / ``Problem.load``, also ``planner.io.save_problem`` /
``load_problem``) is JSON: format "fourier-planner problem", version 1, the robot spec,
its planned joints and locked configuration, and every field (radians, seconds, metres);
non-finite numbers (an unlimited joint, an open tf range) are written as null and read
back as +inf, so a saved failing case replays exactly.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planner._checks import fits_in_memory, is_whole, non_negative, real, seconds, whole, within
from planner._checks import limits as _limits
from planner._checks import vector as _vector
from planner._files import read_json, to_json, write_json_atomic
from planner.exceptions import InvalidInputError
from planner.model.document import Document
from planner.model.objective import IntegralCost, TerminalCost, check_problem_costs, effective_weights
from planner.model.obstacles import Obstacle
from planner.model.problem_checks import MAX_JOINT_VALUE, validate_geometry, validate_goal
from planner.model.problem_file import WHAT as PROBLEM_WHAT
from planner.model.problem_file import read_problem, read_robot, read_search
from planner.model.resolution import check_resolution
from planner.model.targets import FrameTarget, ViaPoint
from planner.model.units import quantity_unit

if TYPE_CHECKING:
    from robots import Robot

DEFAULT_SAMPLES = 101
DEFAULT_TF_MIN_S = 0.01
DEFAULT_CLEARANCE_M = 0.02
PROBLEM_FORMAT = "fourier-planner problem"
VERSION = 1
LIMIT_FIELDS = ("torque_limits", "velocity_limits", "accel_limits", "jerk_limits")
DURATION_RANGE_S = (1e-6, 1e6)  # a motion's duration tf - t0 [s] must lie within this range
JACOBIAN_COPIES = 5  # q, qd, qdd, qddd and tau each have a (grid x n x nx) Jacobian


@dataclass
class Problem:
    """Point-to-point motion of the robot's planned joints, with limits, obstacles and goals.

    Joint values in [rad] ([m] for prismatic joints), times in [s], in ``robot.joints``
    order. Boundary accelerations are free unless given (``qdd0``/``qddf``). The final
    time is fixed at ``tf`` unless ``tf_range = (lo, hi)`` makes it free within
    [lo, hi], in which case ``tf`` is the initial guess (default: ``hi``).

    The final state is ``qf`` in joint space, or an end-effector ``goal`` (a frame
    placed at a position or pose): the final configuration is then free (paper eq. 3),
    ``qf`` if given is only the starting point of the inverse kinematics that makes
    its initial guess, and ``posture`` adds ``posture_weight |qf - posture|^2``.

    Limits are hard constraints at every instant, certified on the dense grid:
    ``True`` takes the URDF's (effort, velocity), ``False``/None means none, a number
    or (n,) array overrides per joint (``inf`` disables one joint). Torque and
    velocity limits are ON by default (a URDF 0 or missing limit means none, so the
    paper's two-link arm is unconstrained); acceleration and jerk limits are off.

    Attributes:
        robot: the robot, with its planned joints and limits.
        q0: initial joint positions (n,).
        qf: final joint positions (n,); with a ``goal``, optional IK starting point.
        qd0, qdf: initial and final joint velocities (n,) [rad/s], default zero.
        qdd0, qddf: fixed boundary accelerations (n,) [rad/s^2], or None for free.
        tf: final time [s] (fixed), or initial guess for a free final time.
        tf_range: (lo, hi) bounds [s] of a free final time, or None for fixed tf.
        t0: initial time [s].
        terms: number K >= 0 of Fourier terms per joint.
        samples: odd number N >= 3 of samples for the cost integral and constraints.
        state_box: keep each joint within [min(q0, qf), max(q0, qf)] (paper's case).
        position_limits: keep joints within the URDF position limits.
        weights: per-joint effort weights (n,), J = int sum_i w_i tau_i^2 dt.
        accel_weight: weight of the regulariser int sum_i qdd_i^2 dt (default 0);
            a small value keeps near-inertialess joints (wrists) from wandering.
        time_weight: cost per second of motion [cost unit / s] (default 0), for
            free-final-time problems that trade effort against duration.
        check_factor: the dense check grid has ``check_factor`` x more intervals.
        torque_limits: |tau_i| <= limit_i [N m]; True = URDF effort limits.
        velocity_limits: |qd_i| <= limit_i [rad/s]; True = URDF velocity limits.
        accel_limits: |qdd_i| <= limit_i [rad/s^2], or None.
        jerk_limits: |qddd_i| <= limit_i [rad/s^3], or None.
        obstacles: world-frame Sphere/Box/Capsule obstacles (or their dicts).
        clearance: least distance [m] between any moving robot geometry and any
            obstacle, and between the bodies of each self-collision pair.
        self_collision: pairs of link (or geometry) names kept ``clearance`` apart.
        goal: end-effector FrameTarget reached at tf, or None for the joint-space qf.
        posture: preferred final configuration (n,) for a goal problem, or None.
        posture_weight: weight of the posture cost [cost unit / rad^2].
        via_points: ViaPoints (joint values or frame targets at given times).
        costs: weights of the built-in cost terms by name (effort, energy, jerk, accel,
            time, posture, terminal; see planner.model.objective); default effort = 1.
            accel_weight, time_weight and posture_weight are aliases of three of them.
        terminal_q, terminal_qd: references (n,) of the terminal cost [rad], [rad/s];
            default the posture (else qf, else q0) and zero.
        custom_costs: user IntegralCost / TerminalCost terms (Python callables).
        fixed_base: plan a floating-base robot as if its base were welded to the world
            at its reference pose (refused otherwise).

    After validation the four limit fields hold (n,) arrays, ``inf`` where unlimited.
    """

    robot: Robot
    q0: np.ndarray
    qf: np.ndarray | None = None
    qd0: np.ndarray | None = None
    qdf: np.ndarray | None = None
    qdd0: np.ndarray | None = None
    qddf: np.ndarray | None = None
    tf: float | None = None
    tf_range: tuple[float, float] | None = None
    t0: float = 0.0
    terms: int = 2
    samples: int = DEFAULT_SAMPLES
    state_box: bool = False
    position_limits: bool = True
    weights: np.ndarray | None = None
    accel_weight: float = 0.0
    time_weight: float = 0.0
    check_factor: int = 10
    torque_limits: bool | float | np.ndarray | None = True
    velocity_limits: bool | float | np.ndarray | None = True
    accel_limits: float | np.ndarray | None = None
    jerk_limits: float | np.ndarray | None = None
    obstacles: Sequence[Obstacle] = ()
    clearance: float = DEFAULT_CLEARANCE_M
    self_collision: Sequence[tuple[str, str]] = ()
    goal: FrameTarget | None = None
    posture: np.ndarray | None = None
    posture_weight: float = 1.0
    via_points: Sequence[ViaPoint] = ()
    costs: Mapping[str, float] | None = None
    terminal_q: np.ndarray | None = None
    terminal_qd: np.ndarray | None = None
    custom_costs: Sequence[IntegralCost | TerminalCost] = ()
    fixed_base: bool = False
    _validated: bool = field(default=False, init=False, repr=False)

    def __post_init__(self) -> None:
        self.validate()

    def to_dict(self) -> dict:
        """JSON document of the validated Problem: robot spec and joints plus every field."""
        p = self
        via = [
            {"time": v.time, "q": v.q, "target": None if v.target is None else v.target.to_dict()}
            for v in p.via_points
        ]
        fields = ("q0", "qf", "qd0", "qdf", "qdd0", "qddf", "tf", "tf_range", "t0", "terms", "samples")
        fields += ("state_box", "position_limits", "weights", "accel_weight", "time_weight", "check_factor")
        fields += ("costs", "terminal_q", "terminal_qd", "fixed_base")
        if p.custom_costs:
            names = ", ".join(t.name for t in p.custom_costs)
            raise InvalidInputError(f"a problem with Python cost callables ({names}) cannot be saved as JSON")
        return to_json(
            {
                "format": PROBLEM_FORMAT,
                "version": VERSION,
                "robot": p.robot.source or p.robot.name,
                "joints": list(p.robot.joints),
                "locked_configuration": p.robot.locked_configuration,
                **{k: getattr(p, k) for k in (*fields, *LIMIT_FIELDS)},
                "obstacles": [o.to_dict() for o in p.obstacles],
                "clearance": p.clearance,
                "self_collision": [list(pair) for pair in p.self_collision],
                "goal": None if p.goal is None else p.goal.to_dict(),
                "posture": p.posture,
                "posture_weight": p.posture_weight,
                "via_points": via,
            }
        )

    @classmethod
    def from_dict(
        cls, doc: object, path: object = "<dict>", load_robot: Callable[..., Robot] | None = None
    ) -> Problem:
        """A Problem from its JSON document, reloading its robot by spec (``path`` names it in errors).

        Every key is checked (:mod:`planner.model.problem_file`); keys left out take the defaults.
        ``load_robot(spec=..., joints=..., reference=...)`` loads the robot (default
        :func:`robots.load`; worker processes pass a cache of the robots they loaded).
        """
        import robots

        checked = Document.of(doc, PROBLEM_WHAT, path, PROBLEM_FORMAT, VERSION)  # type: ignore[arg-type]
        spec = read_robot(checked)
        try:
            robot = (load_robot or robots.load)(**spec)
        except InvalidInputError as exc:
            raise type(exc)(f"{PROBLEM_WHAT} '{path}': {exc}") from None
        fields = read_problem(checked, robot.joints)
        read_search(checked)  # terms = "auto" with bad max_terms / terms_tol fails here too
        try:
            return cls(robot, **fields)
        except InvalidInputError as exc:
            raise type(exc)(f"{PROBLEM_WHAT} '{path}': {exc}") from None

    @staticmethod
    def search_options(doc: object, path: object = "<dict>") -> dict:
        """The solve() options a saved problem document carries: ``{"terms": "auto", ...}`` or {}.

        A document with ``"terms": "auto"`` loads as a K = 1 Problem; solve it with these
        options (``fourier-plan plan`` and ``batch`` do) to run the terms search.
        """
        return read_search(Document.of(doc, PROBLEM_WHAT, path, PROBLEM_FORMAT, VERSION))  # type: ignore[arg-type]

    def save(self, path) -> None:
        """Save as JSON, atomically (:meth:`load` reads it back): a failing case can be replayed."""
        write_json_atomic(self.to_dict(), path)

    @classmethod
    def load(cls, path) -> Problem:
        """Read a Problem saved by :meth:`save`, reloading its robot by spec."""
        return cls.from_dict(read_json(path, PROBLEM_WHAT), path)

    def with_terms(self, terms: int) -> Problem:
        """This problem with ``terms`` Fourier terms per joint (K checked against the samples).

        The other fields are already validated, so they are shared, not checked again: terms="auto"
        builds one problem per K (0.5 ms each through ``dataclasses.replace``).
        """
        K = whole(terms, "terms (K)", 0)
        check_resolution(K, self.samples)
        other = copy.copy(self)
        other.terms = K
        other._check_size()
        return other

    @property
    def n(self) -> int:
        """Number of planned joints."""
        return self.robot.n

    @property
    def cost_weights(self) -> dict[str, float]:
        """Weight of every built-in cost term (``costs``, else the alias fields, else the defaults)."""
        aliases = {k: getattr(self, k) for k in ("accel_weight", "time_weight", "posture_weight")}
        return effective_weights(self.costs or {}, aliases)

    @property
    def free_time(self) -> bool:
        """True when the final time is a decision variable."""
        return self.tf_range is not None

    @property
    def free_final(self) -> bool:
        """True when the final configuration is a decision variable (end-effector goal)."""
        return self.goal is not None

    def validate(self) -> None:
        """Convert and check every field; raise InvalidInputError naming the first bad one."""
        n, joints = self.robot.n, self.robot.joints
        if self.robot.floating_base and not self.fixed_base:
            raise InvalidInputError(
                f"robot '{self.robot.name}' has a floating base; the planner would hold it at its reference "
                "pose: give fixed_base=True (command line --fixed-base) if the base is welded to the world"
            )
        self.q0 = _vector(self.q0, n, "q0", joints)
        if self.goal is None and self.qf is None:
            raise InvalidInputError("give qf (final joint positions) or goal (an end-effector FrameTarget)")
        if self.qf is not None:
            self.qf = _vector(self.qf, n, "qf", joints)
        zeros = np.zeros(n)
        self.qd0 = zeros.copy() if self.qd0 is None else _vector(self.qd0, n, "qd0", joints)
        self.qdf = zeros.copy() if self.qdf is None else _vector(self.qdf, n, "qdf", joints)
        if self.qdd0 is not None:
            self.qdd0 = _vector(self.qdd0, n, "qdd0", joints)
        if self.qddf is not None:
            self.qddf = _vector(self.qddf, n, "qddf", joints)
        if is_whole(self.terms) and self.terms < 0:
            raise InvalidInputError(f"terms (K) must be >= 0, got {self.terms}")
        self.terms = whole(self.terms, "terms (K)", 0)
        if not is_whole(self.samples) or self.samples < 3 or self.samples % 2 == 0:
            raise InvalidInputError(
                f"samples must be an odd whole number >= 3 (Simpson's rule), got {self.samples!r}"
            )
        self.samples = int(self.samples)
        check_resolution(self.terms, self.samples)
        self.check_factor = whole(self.check_factor, "check_factor", 1)
        self.t0 = real(self.t0, "t0", noun="number of seconds")
        if self.tf_range is not None:
            try:
                lo, hi = self.tf_range
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"tf_range must be a pair (lo, hi) of durations [s], got {self.tf_range!r}"
                ) from None
            lo = seconds(lo, "tf_range lower bound")
            try:
                hi = float(hi)
            except (TypeError, ValueError):
                raise InvalidInputError(
                    f"tf_range upper bound must be a number of seconds (inf: none), got {hi!r}"
                ) from None
            if np.isnan(hi) or hi < lo:
                raise InvalidInputError(f"tf_range upper bound must be >= lower bound {lo}, got {hi}")
            if not np.isfinite(hi) and self.tf is None:
                raise InvalidInputError("tf_range with no upper bound needs an initial guess tf")
            self.tf_range = (lo, hi)
            tf = hi if self.tf is None else seconds(self.tf, "tf")
            if not lo <= tf <= hi:
                raise InvalidInputError(f"initial guess tf = {tf} is outside tf_range [{lo}, {hi}]")
            self.tf = tf
        else:
            self.tf = 1.0 if self.tf is None else seconds(self.tf, "tf")
        if self.tf <= self.t0 or (self.tf_range is not None and self.tf_range[0] <= self.t0):
            raise InvalidInputError(f"final time must be later than t0 = {self.t0} s, got tf = {self.tf}")
        self._validate_scale()
        if self.weights is None:
            self.weights = np.ones(n)
        else:
            self.weights = _vector(self.weights, n, "weights", joints)
            if np.any(self.weights < 0):
                raise InvalidInputError(f"weights must be >= 0, got {self.weights.tolist()}")
        for name in ("accel_weight", "time_weight"):
            setattr(self, name, non_negative(getattr(self, name), name))
        if self.position_limits:
            self.robot.check_within_limits(self.q0, "q0")
            if self.qf is not None:
                self.robot.check_within_limits(self.qf, "qf")
        self._validate_limits()
        validate_goal(self)
        validate_geometry(self)
        check_problem_costs(self)
        self._validated = True

    def nlp_bytes(self) -> int:
        """A lower estimate of the memory [bytes] the NLP needs: Jacobians on the dense check grid.

        JACOBIAN_COPIES arrays of (dense grid points x n x nx) doubles, nx = n (3 + 2K) + 1
        decision variables at most.
        """
        dense = (self.samples - 1) * self.check_factor + 1
        nx = self.n * (3 + 2 * self.terms) + 1
        return 8 * JACOBIAN_COPIES * dense * self.n * nx

    def _validate_scale(self) -> None:
        """Boundary values within +-MAX_JOINT_VALUE, a duration in DURATION_RANGE_S, the NLP in memory."""
        joints, top = self.robot.joints, MAX_JOINT_VALUE
        for what, unit in (("q0", "rad"), ("qf", "rad"), ("qd0", "rad/s"), ("qdf", "rad/s")):
            if getattr(self, what) is not None:
                within(getattr(self, what), top, what, joints, unit)
        for what in ("qdd0", "qddf"):
            if getattr(self, what) is not None:
                within(getattr(self, what), top, what, joints, "rad/s^2")
        lo, hi = DURATION_RANGE_S
        for what, end in (("tf", self.tf), ("tf_range lower bound", (self.tf_range or (self.tf,))[0])):
            if not lo <= end - self.t0 <= hi:
                raise InvalidInputError(
                    f"{what} = {end:g} s gives a motion of {end - self.t0:g} s; "
                    f"durations tf - t0 must lie within [{lo:g}, {hi:g}] s"
                )
        self._check_size()

    def _check_size(self) -> None:
        """InvalidInputError unless the NLP fits in memory (:meth:`nlp_bytes`)."""
        size = f"{self.terms} terms x {self.samples} samples x check_factor {self.check_factor}"
        fits_in_memory(self.nlp_bytes(), f"{size} x {self.n} joints", "use fewer terms or samples")

    def _validate_limits(self) -> None:
        robot, n, joints = self.robot, self.robot.n, self.robot.joints
        self.torque_limits = _limits(self.torque_limits, robot.effort_limit, n, "torque_limits", joints)
        self.velocity_limits = _limits(
            self.velocity_limits, robot.velocity_limit, n, "velocity_limits", joints
        )
        self.accel_limits = _limits(self.accel_limits, None, n, "accel_limits", joints)
        self.jerk_limits = _limits(self.jerk_limits, None, n, "jerk_limits", joints)
        checks = [
            ("qd0", self.qd0, self.velocity_limits, "qd"),
            ("qdf", self.qdf, self.velocity_limits, "qd"),
        ]
        checks += [(k, v, self.accel_limits, "qdd") for k, v in (("qdd0", self.qdd0), ("qddf", self.qddf))]
        for what, value, limit, quantity in checks:
            if value is None:
                continue
            bad = np.flatnonzero(np.abs(value) > limit + 1e-12)
            if bad.size:
                i = int(bad[0])
                unit = quantity_unit(quantity, robot.prismatic[i])
                raise InvalidInputError(
                    f"{what}[{i}] = {value[i]:.6g} {unit} for joint '{joints[i]}' exceeds its limit "
                    f"{limit[i]:.6g} {unit}"
                )
