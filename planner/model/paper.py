"""The paper's Example 1 as ready-made problems: the canonical test and benchmark cases.

Two-link arm of Figure 1, q from (0, 30) deg to (120, 60) deg at rest, K = 2 Fourier
terms, control effort J = int (T1^2 + T2^2) dt [N^2 m^2 s].
"""

from __future__ import annotations

import numpy as np

from planner.model.problem import Problem

Q0_DEG = (0.0, 30.0)
QF_DEG = (120.0, 60.0)
TERMS = 2
TF_MAX_S = 2.0
TF_MIN_S = 0.01

# The paper's reported performance indices [N^2 m^2 s] (Example 1, section 6).
PAPER_COST = {
    "cubic": 387.5,
    "state_constrained": 341.8,
    "unconstrained": 122.9,
    "free_time": 20.7,
}
CASES = tuple(PAPER_COST)
CASE_TITLES = {
    "cubic": "cubic polynomial (tf = 1 s)",
    "state_constrained": "state constrained (tf = 1 s)",
    "unconstrained": "unconstrained (tf = 1 s)",
    "free_time": "free final time (tf <= 2 s)",
}


def example1(case: str, robot=None, samples: int | None = None, terms: int = TERMS) -> Problem:
    """Problem of an Example 1 case; "cubic" is the unconstrained problem (its guess is the cubic)."""
    import robots

    if case not in PAPER_COST:
        raise ValueError(f"unknown Example 1 case {case!r}; allowed: {', '.join(CASES)}")
    robot = robots.load(robots.TWO_LINK_NAME) if robot is None else robot
    kwargs = {} if samples is None else {"samples": samples}
    return Problem(
        robot,
        np.deg2rad(Q0_DEG),
        np.deg2rad(QF_DEG),
        tf=None if case == "free_time" else 1.0,
        tf_range=(TF_MIN_S, TF_MAX_S) if case == "free_time" else None,
        terms=terms,
        state_box=case == "state_constrained",
        **kwargs,
    )
