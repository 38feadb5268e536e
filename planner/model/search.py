"""The tables of a search over plans: J per number of terms, and every start of a multi-start.

Rows of :attr:`planner.Result.cost_by_terms` (``solve(..., terms="auto")``) and
:attr:`planner.Result.starts` (``solve(..., starts=N)``), with their JSON form in
the trajectory file. Costs are in the cost's unit (effort: [N^2 m^2 s]), times in [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from planner.exceptions import InvalidInputError


def _number(value: object) -> float:
    return math.nan if value is None else float(value)  # type: ignore[arg-type]


@dataclass(frozen=True)
class TermsStep:
    """One row of ``terms="auto"``: the plan with ``terms`` Fourier terms per joint."""

    terms: int
    cost: float
    status: str
    solve_time_s: float

    def to_dict(self) -> dict:
        """Plain-JSON form: {terms, cost, status, solve_time_s}."""
        return {
            "terms": self.terms,
            "cost": self.cost,
            "status": self.status,
            "solve_time_s": self.solve_time_s,
        }

    @classmethod
    def from_dict(cls, row: object) -> TermsStep:
        """The row of its JSON form; InvalidInputError if malformed."""
        try:
            return cls(
                int(row["terms"]), _number(row["cost"]), str(row["status"]), float(row["solve_time_s"])
            )
        except (KeyError, TypeError, ValueError):
            raise InvalidInputError(f"trajectory file has a malformed cost_by_terms row: {row!r}") from None


@dataclass(frozen=True)
class StartOutcome:
    """One start of a multi-start solve: index 0 is the cubic guess, the others seeded perturbations.

    ``cost`` is nan when the start raised or its worker died, ``terms`` the K its plan
    ended with (-1 without a plan), ``message`` why it did not succeed ("" if it did).
    """

    index: int
    cost: float
    status: str
    terms: int
    solve_time_s: float
    message: str = ""

    def to_dict(self) -> dict:
        """Plain-JSON form."""
        return {
            "index": self.index, "cost": self.cost, "status": self.status, "terms": self.terms,
            "solve_time_s": self.solve_time_s, "message": self.message,
        }  # fmt: skip

    @classmethod
    def from_dict(cls, row: object) -> StartOutcome:
        """The row of its JSON form; InvalidInputError if malformed."""
        try:
            return cls(
                int(row["index"]), _number(row["cost"]), str(row["status"]), int(row["terms"]),
                float(row["solve_time_s"]), str(row.get("message", "")),
            )  # fmt: skip
        except (KeyError, TypeError, ValueError, AttributeError):
            raise InvalidInputError(f"trajectory file has a malformed starts row: {row!r}") from None


def spread(starts: tuple[StartOutcome, ...]) -> float:
    """max - min cost over the starts that succeeded (0 with fewer than two; nan if none did)."""
    costs = [s.cost for s in starts if s.status == "success"]
    if not costs:
        return math.nan if starts else 0.0
    return float(max(costs) - min(costs))
