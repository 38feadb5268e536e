"""Typed values passed between the solver modules: options, one round's inputs, and an outcome."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from planner.model.result import Status
from planner.nlp.program import NLP


@dataclass(frozen=True)
class Options:
    """What ``solve`` was asked for: the back-end and its limits.

    ``maxiter`` and ``tol`` are per round (None: the back-end's default); ``refine``
    bounds the dense-grid refinement rounds, ``resample`` the re-solves with doubled samples.
    ``callback(iteration, cost, violation, step)`` and ``time_limit`` [s] (the whole
    solve) are honoured by the back-ends that support them (sqp).
    """

    method: str
    maxiter: int | None = None
    tol: float | None = None
    refine: int = 10
    resample: int = 0
    callback: Callable[[int, float, float, float], None] | None = None
    time_limit: float | None = None


@dataclass
class SolveContext:
    """What every stage of one solve shares: the costs, constraints, equalities and options.

    ``scale`` makes the initial guess cost 1 (the solvers see a cost of order 1);
    ``guess`` is the initial decision vector (phase 1 restarts from it); ``deadline`` the
    time.perf_counter() at which ``time_limit`` runs out; ``regulariser`` the sqp
    back-end's tiny extra cost term (never reported); ``iterations`` counts the
    iterations reported to the callback so far, across rounds; ``warm`` what a back-end
    hands on to its next round (sqp: its secant model and penalty); ``cold`` whether the
    solve starts from the problem's own initial guess (no ``x0``).
    """

    costs: list
    constraints: list
    equalities: list
    options: Options
    scale: float
    guess: np.ndarray
    deadline: float | None = None
    regulariser: object | None = None
    iterations: int = 0
    warm: object | None = None
    cold: bool = False


@dataclass
class Round:
    """One back-end call: the program, its scaled objective, the constraints and their active rows.

    ``active[k]`` is the (rows, columns) mask of the solver rows kept of constraint k, or
    None for every row; ``context`` the solve's shared state (deadline, callback count).
    """

    nlp: NLP
    objective: object  # planner.solvers.common.Objective
    constraints: list
    equalities: list
    active: list = field(default_factory=list)
    context: SolveContext | None = None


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
