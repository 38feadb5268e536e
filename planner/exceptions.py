"""One error policy: every error the library raises derives from :class:`PlannerError`.

Bad input raises :class:`InvalidInputError` (also a ``ValueError``) at once, with a
message naming the offending value and what is allowed. A solver that does not
converge is not an exception: the result says so in ``success``/``status``, and
:meth:`planner.Result.raise_for_status` turns that into :class:`SolveError`.
"""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of all fourier-planner errors."""


class InvalidInputError(PlannerError, ValueError):
    """A user-supplied value is outside what is allowed."""


class RobotLoadError(InvalidInputError):
    """The robot specification names no loadable robot."""


class SolveError(PlannerError):
    """Raised by ``Result.raise_for_status()`` for a failed or unconverged plan."""

    def __init__(self, message: str, status: str) -> None:
        super().__init__(message)
        self.status = status
