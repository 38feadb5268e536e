"""fourier-planner: optimal joint trajectories as a quintic plus a Fourier series.

Build a :class:`Problem`, call :func:`solve`, read the :class:`Result`.
"""

from planner.basis import Trajectory
from planner.exceptions import InvalidInputError, PlannerError, RobotLoadError, SolveError
from planner.problem import Problem
from planner.result import Result
from planner.solve import METHODS, solve

__all__ = [
    "METHODS",
    "InvalidInputError",
    "PlannerError",
    "Problem",
    "Result",
    "RobotLoadError",
    "SolveError",
    "Trajectory",
    "solve",
]
