"""Cost terms of the performance index (paper eq. 3): built-in terms and user callables.

Each term maps the samples to a value and its exact gradient; the objective is their sum.
:func:`planner.nlp.assembly.problem_costs` picks the terms a Problem asks for.
"""

from planner.nlp.costs.builtin import (
    ENERGY_SMOOTHING_W,
    Acceleration,
    CostTerm,
    Duration,
    Effort,
    Energy,
    Jerk,
    Posture,
    Terminal,
    integral,
)
from planner.nlp.costs.custom import UserIntegral, UserTerminal

__all__ = [
    "ENERGY_SMOOTHING_W",
    "Acceleration",
    "CostTerm",
    "Duration",
    "Effort",
    "Energy",
    "Jerk",
    "Posture",
    "Terminal",
    "UserIntegral",
    "UserTerminal",
    "integral",
]
