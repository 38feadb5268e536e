"""fourier-planner: optimal joint trajectories as a quintic plus a Fourier series.

Build a :class:`Problem`, call :func:`solve`, read the :class:`Result`. The names below
are re-exported lazily (PEP 562): ``import planner`` (and ``import robots``, which
needs :mod:`planner.exceptions`) loads no scipy.optimize, matplotlib, meshcat or
playwright until a name that needs them is used.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from planner.exceptions import InvalidInputError, PlannerError, RobotLoadError, SolveError

if TYPE_CHECKING:
    from planner.model.basis import Trajectory
    from planner.model.objective import IntegralCost, TerminalCost
    from planner.model.obstacles import Box, Capsule, Sphere
    from planner.model.problem import Problem
    from planner.model.result import Result, Status
    from planner.model.targets import FrameTarget, ViaPoint
    from planner.solvers.batch import batch
    from planner.solvers.dispatch import METHODS, solve
    from planner.solvers.pool import WorkerPool

_LAZY = {
    "Trajectory": "planner.model.basis",
    "IntegralCost": "planner.model.objective",
    "TerminalCost": "planner.model.objective",
    "Box": "planner.model.obstacles",
    "Capsule": "planner.model.obstacles",
    "Sphere": "planner.model.obstacles",
    "Problem": "planner.model.problem",
    "Result": "planner.model.result",
    "Status": "planner.model.result",
    "FrameTarget": "planner.model.targets",
    "ViaPoint": "planner.model.targets",
    "METHODS": "planner.solvers.dispatch",
    "solve": "planner.solvers.dispatch",
    "batch": "planner.solvers.batch",
    "WorkerPool": "planner.solvers.pool",
}

__all__ = [
    "METHODS",
    "Box",
    "Capsule",
    "FrameTarget",
    "IntegralCost",
    "InvalidInputError",
    "PlannerError",
    "Problem",
    "Result",
    "RobotLoadError",
    "SolveError",
    "Sphere",
    "Status",
    "TerminalCost",
    "Trajectory",
    "ViaPoint",
    "WorkerPool",
    "batch",
    "solve",
]


def __getattr__(name: str) -> Any:
    """Import the module of a public name on first use (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
