"""One plan as plotted (:class:`Motion`): samples of its closed form, torques and overlays."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory
from planner.viz import overlays

if TYPE_CHECKING:
    from planner.model.result import Result
    from robots import Robot


@dataclass(frozen=True)
class Motion:
    """One plan as plotted: samples of the closed-form trajectory and its torques.

    ``t`` (N,) [s]; ``q`` [rad], ``qd`` [rad/s], ``tau`` [N m] are (N, n) in ``joints``
    order. ``extra`` carries the overlays (:mod:`planner.viz.overlays`).
    """

    label: str
    robot: str
    joints: tuple[str, ...]
    trajectory: Trajectory
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    extra: dict = field(default_factory=dict)
    loaded: Robot | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_result(cls, result: Result, label: str) -> Motion:
        """A Result's own samples and closed form."""
        return cls(
            label,
            result.robot,
            tuple(result.joints),
            result.trajectory,
            np.asarray(result.t, dtype=float),
            np.asarray(result.q, dtype=float),
            np.asarray(result.qd, dtype=float),
            np.asarray(result.tau, dtype=float),
            dict(result.extra or {}),
        )

    @classmethod
    def from_trajectory(
        cls, robot: Robot, trajectory: Trajectory, label: str, samples: int = 101, extra: dict | None = None
    ) -> Motion:
        """Any closed-form trajectory (e.g. the cubic guess), torques by inverse dynamics."""
        from planner.dynamics.inverse import inverse_dynamics

        t = np.linspace(trajectory.t0, trajectory.tf, samples)
        q, qd, qdd = (trajectory(t, m) for m in range(3))
        tau = inverse_dynamics(robot, robot.model.createData(), q, qd, qdd)
        spec = robot.source or robot.name
        return cls(label, spec, tuple(robot.joints), trajectory, t, q, qd, tau, dict(extra or {}), robot)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def simulated(self) -> overlays.Simulated | None:
        """The simulated (actual) motion in ``extra``, if any."""
        return overlays.simulated(self.extra, self.n)

    def effort(self) -> float:
        """Integral of sum_i tau_i^2 over the samples (Simpson) [N^2 m^2 s]."""
        from scipy.integrate import simpson

        return float(simpson(np.sum(self.tau**2, axis=1), x=self.t))


def as_motions(items: Sequence[Result | Motion], labels: Sequence[str] | None = None) -> list[Motion]:
    """Motions from Results or Motions, relabelled by ``labels`` if given."""
    if labels is not None and len(labels) != len(items):
        raise InvalidInputError(
            f"{len(labels)} label(s) for {len(items)} trajectories; give one label per file"
        )
    if not items:
        raise InvalidInputError("nothing to plot: give at least one trajectory")
    out = []
    for i, item in enumerate(items):
        label = labels[i] if labels is not None else getattr(item, "label", None) or f"plan {i + 1}"
        if isinstance(item, Motion):
            out.append(item if label == item.label else _relabel(item, label))
        else:
            out.append(Motion.from_result(item, label))
    return out


def _relabel(motion: Motion, label: str) -> Motion:
    """The same motion under another legend label."""
    from dataclasses import replace

    return replace(motion, label=label)
