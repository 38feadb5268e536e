"""Typed values passed between the solver modules: options, one round's inputs, and an outcome."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.model.result import Status
from planner.nlp.program import NLP


@dataclass(frozen=True)
class Options:
    """What ``solve`` was asked for: the back-end and its limits.

    ``maxiter`` and ``tol`` are per round (None: the back-end's default); ``refine``
    bounds the dense-grid refinement rounds, ``resample`` the re-solves with doubled samples.
    """

    method: str
    maxiter: int | None = None
    tol: float | None = None
    refine: int = 10
    resample: int = 0


@dataclass
class SolveContext:
    """What every stage of one solve shares: the costs, constraints, equalities and options.

    ``scale`` makes the initial guess cost 1 (the solvers see a cost of order 1);
    ``guess`` is the initial decision vector (phase 1 restarts from it).
    """

    costs: list
    constraints: list
    equalities: list
    options: Options
    scale: float
    guess: np.ndarray


@dataclass
class Round:
    """One back-end call: the program, its scaled objective, the constraints and their active rows.

    ``active[k]`` is the (rows, columns) mask of the solver rows kept of constraint k, or
    None for every row.
    """

    nlp: NLP
    objective: object  # planner.solvers.common.Objective
    constraints: list
    equalities: list
    active: list = field(default_factory=list)


@dataclass
class Outcome:
    """What a back-end (or phase 1) ends with, instead of attributes stuck onto scipy's result.

    ``status`` is the back-end's own code mapped to the Status enum, ``code`` that raw
    code (for back-end-specific retries), ``diagnosis`` phase 1's message naming the
    constraints that cannot be met (None unless it proved infeasibility).
    """

    x: np.ndarray
    status: Status
    message: str
    nit: int = 0
    nfev: int = 0
    diagnosis: str | None = None
    code: int | None = None
