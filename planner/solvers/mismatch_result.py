"""The outcome of a model-mismatch plan: the optimised plan against the cubic it started from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.dynamics.simplified import SimplifiedDynamics
from planner.dynamics.simulate import Simulation
from planner.model.basis import Trajectory
from planner.model.problem import Problem
from planner.model.result import Result, Status
from planner.nlp.program import NLP
from planner.solvers.mismatch_cost import MismatchCost, TrackingErrors


@dataclass
class MismatchResult:
    """The plan optimised for a simplified model, against the cubic plan it started from.

    ``open_loop``/``closed_loop`` are the tracking errors of the initial (cubic) and
    optimised plans, both re-simulated at the reporting tolerances ``rtol``/``atol``;
    ``initial_simulation``/``simulation`` the corresponding actual motions. ``nit``
    counts Jacobians, ``nfev`` cost evaluations, ``nsim`` all simulations the
    optimiser ran; ``margins`` the worst position-limit / state-box margins of the
    optimised plan on the dense grid (the optimisation itself is unconstrained).
    """

    problem: Problem
    neglect: frozenset[str]
    label: str
    cost: MismatchCost
    x0: np.ndarray
    x: np.ndarray
    initial_trajectory: Trajectory
    trajectory: Trajectory
    initial_simulation: Simulation
    simulation: Simulation
    open_loop: TrackingErrors
    closed_loop: TrackingErrors
    success: bool
    status: Status
    message: str
    gradient: str
    nit: int
    nfev: int
    nsim: int
    solve_time_s: float
    margins: dict[str, float] = field(default_factory=dict)

    @property
    def reduction(self) -> float:
        """J(cubic) / J(optimised): how many times better the optimised plan is tracked."""
        return self.open_loop.cost / self.closed_loop.cost if self.closed_loop.cost > 0 else np.inf

    def summary(self) -> str:
        """A few human-readable lines: J, final and RMS errors [deg] of both plans."""
        p = self.problem
        rows = [
            f"robot {p.robot.source or p.robot.name}, simplified model {self.label}, "
            f"tf {self.trajectory.tf:.6g} s",
            f"J = {self.cost.final_weight:g} |e(tf)|^2 + int |e|^2 dt"
            + (f" + {self.cost.final_rate_weight:g} |e'(tf)|^2" if self.cost.final_rate_weight else "")
            + (f" + {self.cost.rate_weight:g} int |e'|^2 dt" if self.cost.rate_weight else "")
            + "  (e = actual - planned)",
            f"{'plan':<12}{'J':>12}   {'final error [deg]':<28}{'RMS error [deg]'}",
        ]
        for name, err in (("cubic", self.open_loop), ("optimised", self.closed_loop)):
            final = " ".join(f"{v:8.4f}" for v in np.degrees(err.final_error))
            rms = " ".join(f"{v:8.4f}" for v in np.degrees(err.rms_error))
            rows.append(f"{name:<12}{err.cost:>12.4g}   {final:<28}{rms}")
        rows.append(
            f"J reduced {self.reduction:.3g}x; status {self.status} ({self.message}); "
            f"{self.nit} iterations, {self.nfev} cost evaluations, {self.nsim} simulations, "
            f"{self.solve_time_s:.1f} s"
        )
        return "\n".join(rows)

    def summary_dict(self) -> dict:
        """JSON-ready summary of the open-loop (cubic) and closed-loop (optimised) errors."""
        p = self.problem
        return {
            "robot": p.robot.source or p.robot.name,
            "joints": list(p.robot.joints),
            "neglect": sorted(self.neglect),
            "model": self.label,
            "weights": {
                "final": self.cost.final_weight,
                "rate": self.cost.rate_weight,
                "final_rate": self.cost.final_rate_weight,
            },
            "tf": self.trajectory.tf,
            "terms": p.terms,
            "samples": p.samples,
            "open_loop": self.open_loop.to_dict(),
            "closed_loop": self.closed_loop.to_dict(),
            "reduction": self.reduction,
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "gradient": self.gradient,
            "iterations": self.nit,
            "evaluations": self.nfev,
            "simulations": self.nsim,
            "solve_time_s": self.solve_time_s,
            "margins": dict(self.margins),
        }

    def to_result(self) -> Result:
        """A planner Result of the optimised plan, for :mod:`planner.io` files.

        ``cost`` is J (eq. 18) of the optimised plan, ``initial_cost`` the cubic's;
        ``tau`` holds the simplified-model torques the controller applies [N m];
        ``extra["simulated"]`` the simulated actual motion (shared convention) and
        ``extra["mismatch"]`` the error summary.
        """
        p = self.problem
        nlp = NLP(p)
        smp = nlp.evaluate(self.x, derivatives=False, dynamics=False)
        tau = SimplifiedDynamics(p.robot, self.neglect).torques(smp.q, smp.qd, smp.qdd)
        sim = self.simulation
        return Result(
            robot=p.robot.source or p.robot.name,
            joints=p.robot.joints,
            trajectory=self.trajectory,
            cost=self.closed_loop.cost,
            initial_cost=self.open_loop.cost,
            success=self.success,
            status=self.status,
            message=self.message,
            method=f"least-squares ({self.gradient})",
            nit=self.nit,
            nfev=self.nfev,
            solve_time_s=self.solve_time_s,
            x=self.x.copy(),
            t=smp.t,
            q=smp.q,
            qd=smp.qd,
            qdd=smp.qdd,
            tau=tau,
            cost_terms=dict(self.closed_loop.cost_terms),
            margins=dict(self.margins),
            extra={
                "simulated": {
                    "label": sim.label,
                    "t": sim.t.tolist(),
                    "q": sim.q.tolist(),
                    "qd": sim.qd.tolist(),
                },
                "torque_model": self.label,
                "mismatch": self.summary_dict(),
            },
        )
