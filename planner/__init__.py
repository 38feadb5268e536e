"""fourier-planner: optimal joint trajectories as a quintic plus a Fourier series.

Build a :class:`Problem`, call :func:`solve`, read the :class:`Result`.
"""

from planner.basis import Trajectory
from planner.exceptions import InvalidInputError, PlannerError, RobotLoadError, SolveError
from planner.goals import FrameTarget, ViaPoint
from planner.obstacles import Box, Capsule, Sphere
from planner.problem import Problem
from planner.result import Result
from planner.solve import METHODS, solve

__all__ = [
    "METHODS",
    "Box",
    "Capsule",
    "FrameTarget",
    "InvalidInputError",
    "PlannerError",
    "Problem",
    "Result",
    "RobotLoadError",
    "SolveError",
    "Sphere",
    "Trajectory",
    "ViaPoint",
    "solve",
]
