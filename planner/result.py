"""The result of a plan, in the spirit of scipy's ``OptimizeResult``."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planner.basis import Trajectory
from planner.exceptions import SolveError

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from robots import Robot

# Status values: "success" is the only one with success=True.
STATUSES = {
    "success": "converged and every constraint holds on the dense check grid",
    "max_iterations": "the iteration limit was reached before convergence",
    "constraint_violated": "a constraint is violated beyond tolerance on the dense check grid",
    "infeasible": "the solver found no point that satisfies the constraints",
    "failed": "the solver stopped without converging",
}


@dataclass
class Result:
    """A planned trajectory and how it was found.

    Sampled arrays are (N, n) in ``joints`` order: ``q`` [rad], ``qd`` [rad/s],
    ``qdd`` [rad/s^2], ``tau`` [N m] at times ``t`` [s]. ``trajectory`` is the
    closed form, evaluable at any time. ``cost`` and ``initial_cost`` (the cubic
    guess) are in the cost's unit (effort: [N^2 m^2 s]).
    """

    robot: str
    joints: tuple[str, ...]
    trajectory: Trajectory
    cost: float
    initial_cost: float
    success: bool
    status: str
    message: str
    method: str
    nit: int
    nfev: int
    solve_time_s: float
    x: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    cost_terms: dict[str, float] = field(default_factory=dict)
    margins: dict[str, float] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @property
    def tf(self) -> float:
        """Final time [s]."""
        return self.trajectory.tf

    @property
    def improvement(self) -> float:
        """initial_cost / cost: how many times cheaper than the cubic guess."""
        return self.initial_cost / self.cost if self.cost > 0 else np.inf

    def raise_for_status(self) -> None:
        """Raise SolveError unless the plan succeeded."""
        if not self.success:
            raise SolveError(f"plan {self.status}: {self.message}", self.status)

    def save(self, path: str | Path) -> None:
        """Write the JSON trajectory file (schema in planner.io), atomically."""
        from planner.io import save_result

        save_result(self, path)

    def to_html(self, path: str | Path, robot: Robot | str | None = None, fps: int = 30) -> Path:
        """Write a self-contained HTML animation of the motion (see planner.replay)."""
        from planner.replay import write_html

        return write_html(self, path, robot=robot, fps=fps)

    def replay(self, robot: Robot | str | None = None, speed: float = 1.0, loops: int | None = None) -> int:
        """Play the motion in a browser via a local meshcat server until Ctrl-C (planner.replay)."""
        from planner.replay import replay

        return replay(self, robot=robot, speed=speed, loops=loops)

    def summary(self) -> str:
        """A few human-readable lines."""
        lines = [
            f"robot {self.robot}, joints {', '.join(self.joints)}",
            f"status {self.status} ({self.message})",
            f"cost {self.cost:.6g} (cubic guess {self.initial_cost:.6g}), tf {self.tf:.6g} s",
            f"method {self.method}, {self.nit} iterations, {self.nfev} evaluations, "
            f"{self.solve_time_s * 1e3:.1f} ms",
        ]
        for name, m in self.margins.items():
            lines.append(f"worst margin {name}: {m:.3g}")
        return "\n".join(lines)
