"""The result of a plan (in the spirit of scipy's ``OptimizeResult``), its status and its file.

JSON trajectory file, schema version 1, units radians / seconds / newton metres ([m],
[N] for prismatic joints); every per-joint list is in ``joints`` order:

    format        "fourier-planner trajectory"
    version       1
    robot         robot spec: "two-link", an example-robot-data name or a URDF path
    joints        planned joint names (n)
    t0, tf        initial and final time [s]
    cost          performance index at the solution (effort: [N^2 m^2 s])
    initial_cost  the initial guess's cost (the cubic's, unless x0 was given)
    success, status, message, method, iterations, evaluations, solve_time_s
    cost_terms    {name: weighted value}; cost_terms_unweighted {name: value in the term's
                  unit}; cost_weights {name: weight}; margins: {constraint: worst margin on the dense grid}
                  (a joint limit's prismatic joints apart: "velocity_limits[prismatic]" [m/s])
    parameters    closed form: terms K, q0 qd0 qdd0 qf qdf qddf (n each), a b (n x K)
    t             N sample times [s]
    q qd qdd tau  N rows of n values: [rad], [rad/s], [rad/s^2], [N m]
    extra         free-form additions (e.g. simulated motion), may be absent
    cost_by_terms terms="auto": [{terms, cost, status, solve_time_s}] per K tried, may be absent
    starts        multi-start: [{index, cost, status, terms, solve_time_s, message}], may be absent

Loading rebuilds the closed-form trajectory from ``parameters``, so it is reproduced
exactly at any time, not only at the samples. Non-finite numbers are written as null.
Drawing a Result is :mod:`planner.viz`'s job (``planner.viz.write_html``/``replay``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from planner._files import to_json, write_json_atomic
from planner.exceptions import SolveError
from planner.model.basis import Trajectory
from planner.model.document import Document
from planner.model.result_file import WHAT, read_trajectory, result_fields
from planner.model.search import StartOutcome, TermsStep, spread

FORMAT = "fourier-planner trajectory"
VERSION = 1


class Status(str, Enum):
    """How a plan ended; str-valued, so JSON files and CLI output carry the plain strings."""

    SUCCESS = "success"
    MAX_ITERATIONS = "max_iterations"
    CONSTRAINT_VIOLATED = "constraint_violated"
    INFEASIBLE = "infeasible"
    FAILED = "failed"
    TIME_LIMIT = "time_limit"
    INITIAL_GUESS = "initial_guess"

    __str__ = str.__str__  # f"{status}" is "success", not "Status.SUCCESS"
    __format__ = str.__format__

    @property
    def meaning(self) -> str:
        """One line on what the status means."""
        return STATUSES[self.value]


# Status values: "success" is the only one with success=True.
STATUSES = {
    "success": "converged and every constraint holds on the dense check grid",
    "max_iterations": "the iteration limit was reached before convergence",
    "constraint_violated": "a constraint is violated beyond tolerance on the dense check grid",
    "infeasible": "the solver found no point that satisfies the constraints",
    "failed": "the solver stopped without converging",
    "time_limit": "the time limit was reached; the best feasible point found is returned",
    "initial_guess": "the initial guess, not optimised (plan --initial-guess-only)",
}


def as_status(value: object) -> Status | str:
    """The Status of a stored string; an unknown string (a newer file) is kept as it is."""
    try:
        return Status(str(value))
    except ValueError:
        return str(value)


@dataclass
class Result:
    """A planned trajectory and how it was found.

    Sampled arrays are (N, n) in ``joints`` order: ``q`` [rad], ``qd`` [rad/s],
    ``qdd`` [rad/s^2], ``tau`` [N m] at times ``t`` [s]. ``trajectory`` is the
    closed form, evaluable at any time. ``cost`` and ``initial_cost`` (the initial
    guess: the cubic's unless ``x0`` was given) are in the cost's unit (effort:
    [N^2 m^2 s]). ``cost_by_terms`` is the table of ``terms="auto"`` and ``starts``
    every start of ``starts=N`` (empty otherwise; :mod:`planner.model.search`).
    """

    robot: str
    joints: tuple[str, ...]
    trajectory: Trajectory
    cost: float
    initial_cost: float
    success: bool
    status: Status | str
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
    cost_terms_unweighted: dict[str, float] = field(default_factory=dict)
    cost_weights: dict[str, float] = field(default_factory=dict)
    cost_by_terms: tuple[TermsStep, ...] = ()
    starts: tuple[StartOutcome, ...] = ()

    def __repr__(self) -> str:
        """A few lines: status, cost, tf, joints, solve time (no arrays)."""
        from planner.model.report import short_repr

        return short_repr(self)

    def sample(self, rate: float, robot=None):
        """The closed form at t0, t0 + 1/rate, ..., tf [s] with RNEA torques (planner.model.export)."""
        from planner.model.export import sample

        return sample(self, rate, robot)

    @property
    def starts_spread(self) -> float:
        """max - min cost of the starts that succeeded (0 with fewer than two, nan if none did)."""
        return spread(self.starts)

    @property
    def tf(self) -> float:
        """Final time [s]."""
        return self.trajectory.tf

    @property
    def improvement(self) -> float:
        """initial_cost / cost: how many times cheaper than the initial guess."""
        return self.initial_cost / self.cost if self.cost > 0 else np.inf

    def raise_for_status(self) -> None:
        """Raise SolveError unless the plan succeeded."""
        if not self.success:
            raise SolveError(f"plan {self.status}: {self.message}", str(self.status))

    def summary(self) -> str:
        """A few human-readable lines: cost with units, each term, one line per constraint kind."""
        from planner.model.report import summary

        return summary(self)

    def summary_dict(self) -> dict:
        """The one JSON summary of a plan (``fourier-plan plan --json``), JSON-safe."""
        return to_json(
            {
                "robot": self.robot,
                "joints": list(self.joints),
                "cost": self.cost,
                "initial_cost": self.initial_cost,
                "tf": self.tf,
                "status": self.status,
                "success": self.success,
                "message": self.message,
                "method": self.method,
                "iterations": self.nit,
                "evaluations": self.nfev,
                "solve_time_s": self.solve_time_s,
                "margins": self.margins,
                "cost_terms": self.cost_terms,
                "cost_terms_unweighted": self.cost_terms_unweighted,
                "cost_weights": self.cost_weights,
                "cost_by_terms": [r.to_dict() for r in self.cost_by_terms],
                "starts": [s.to_dict() for s in self.starts],
                "starts_spread": self.starts_spread if self.starts else None,
            }
        )

    # -- the trajectory file ----------------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON document of the trajectory file (see the module docstring for the schema)."""
        tr = self.trajectory
        return to_json(
            {
                "format": FORMAT,
                "version": VERSION,
                "robot": self.robot,
                "joints": list(self.joints),
                "t0": tr.t0,
                "tf": tr.tf,
                "cost": self.cost,
                "initial_cost": self.initial_cost,
                "success": self.success,
                "status": self.status,
                "message": self.message,
                "method": self.method,
                "iterations": self.nit,
                "evaluations": self.nfev,
                "solve_time_s": self.solve_time_s,
                "cost_terms": self.cost_terms,
                "cost_terms_unweighted": self.cost_terms_unweighted,
                "cost_weights": self.cost_weights,
                "margins": self.margins,
                "parameters": {
                    "terms": tr.fourier_terms,
                    "q0": tr.q0,
                    "qd0": tr.qd0,
                    "qdd0": tr.qdd0,
                    "qf": tr.qf,
                    "qdf": tr.qdf,
                    "qddf": tr.qddf,
                    "a": np.asarray(tr.a).reshape(tr.n, tr.fourier_terms),
                    "b": np.asarray(tr.b).reshape(tr.n, tr.fourier_terms),
                },
                "t": self.t,
                "q": self.q,
                "qd": self.qd,
                "qdd": self.qdd,
                "tau": self.tau,
                "x": self.x,
                "extra": self.extra,
                "cost_by_terms": [r.to_dict() for r in self.cost_by_terms],
                "starts": [s.to_dict() for s in self.starts],
            }
        )

    def save(self, path: str | Path) -> None:
        """Write the JSON trajectory file, atomically."""
        write_json_atomic(self.to_dict(), path)

    @classmethod
    def from_dict(cls, doc: dict, path: str | Path = "<dict>") -> Result:
        """A Result from a trajectory document, every key checked (``path`` names it in errors)."""
        fields = result_fields(Document(doc, WHAT, path))
        return cls(**{**fields, "status": as_status(fields["status"])})

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Load a JSON trajectory file back into a Result with its exact closed form."""
        return cls.from_dict(load_document(path), path)


def trajectory_from_dict(doc: dict, path: str | Path = "<dict>") -> Trajectory:
    """The closed-form Trajectory of a trajectory document (checked like :meth:`Result.from_dict`)."""
    return read_trajectory(Document(doc, WHAT, path))


def load_document(path: str | Path) -> dict:
    """The JSON object of a trajectory file, its format and version checked."""
    return Document.read(path, WHAT, FORMAT, VERSION).data
