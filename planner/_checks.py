"""The one set of input validators: each converts a value or raises InvalidInputError naming it.

Layer 0: imports only numpy and :mod:`planner.exceptions`. Every message names the
offending value (``what``) and what is allowed, in the quantity's unit where it has one
(``noun`` such as "number of seconds" or "distance", ``unit`` such as " [m]").
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from planner.exceptions import InvalidInputError


def _bound(above: float | None, at_least: float | None) -> str:
    if above is not None:
        return f" > {above:g}"
    if at_least is not None:
        return f" >= {at_least:g}"
    return ""


def real(
    value: object,
    what: str,
    *,
    above: float | None = None,
    at_least: float | None = None,
    noun: str = "number",
    unit: str = "",
    note: str = "",
    bound_first: bool = True,
) -> float:
    """A finite float, optionally ``> above`` or ``>= at_least``, else InvalidInputError.

    The messages read "{what} must be a {noun}{bound}{unit}, got ..." for a value that is no
    number and "{what} must be a finite {noun}{bound}{unit}{note}, got ..." for one outside
    the bound (``bound_first=False`` leaves the bound out of the first message).
    """
    bound = _bound(above, at_least)
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        first = bound if bound_first else ""
        raise InvalidInputError(f"{what} must be a {noun}{first}{unit}, got {value!r}") from None
    ok = np.isfinite(v) and (above is None or v > above) and (at_least is None or v >= at_least)
    if not ok:
        raise InvalidInputError(f"{what} must be a finite {noun}{bound}{unit}{note}, got {value!r}")
    return v


def non_negative(value: object, what: str) -> float:
    """A finite float >= 0, or InvalidInputError naming ``what``."""
    return real(value, what, at_least=0.0)


def seconds(value: object, what: str) -> float:
    """A finite duration or time > 0 [s]."""
    return real(value, what, above=0.0, noun="number of seconds")


def metres(value: object, what: str) -> float:
    """A finite length > 0 [m]."""
    return real(value, what, above=0.0, noun="number of metres")


def positive_number(value: object, what: str) -> float:
    """A finite number > 0 that is already numeric (int or float; no strings): tolerances."""
    if isinstance(value, bool) or not (
        isinstance(value, (int, float, np.integer, np.floating)) and np.isfinite(value) and value > 0
    ):
        raise InvalidInputError(f"{what} must be a positive number, got {value!r}")
    return float(value)


def is_whole(value: object) -> bool:
    """True for an int or numpy integer that is not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def whole(
    value: object,
    what: str,
    minimum: int = 0,
    *,
    maximum: int | None = None,
    detail: str | None = None,
    optional: bool = False,
) -> int | None:
    """A whole number (not a bool) >= ``minimum`` (and <= ``maximum``), else InvalidInputError.

    ``detail`` replaces the " >= minimum" part of the message; ``optional`` lets None through.
    """
    if optional and value is None:
        return None
    ok = is_whole(value) and value >= minimum and (maximum is None or value <= maximum)  # type: ignore[operator]
    if not ok:
        text = f" >= {minimum}" if detail is None else detail
        raise InvalidInputError(f"{what} must be a whole number{text}, got {value!r}")
    return int(value)  # type: ignore[arg-type]


def choice(value: object, what: str, allowed: Sequence[str]) -> str:
    """One of ``allowed`` (case-insensitive), in its canonical spelling."""
    names = {a.lower(): a for a in allowed}
    if not isinstance(value, str) or value.lower() not in names:
        raise InvalidInputError(f"unknown {what} {value!r}; allowed: {', '.join(allowed)}")
    return names[value.lower()]


def _joint_count(arr: np.ndarray, n: int, what: str, joints: tuple[str, ...]) -> None:
    if arr.size != n:
        raise InvalidInputError(
            f"{what} has {arr.size} values; robot has {n} planned joints ({', '.join(joints)})"
        )


def vector(value: object, n: int, what: str, joints: tuple[str, ...]) -> np.ndarray:
    """One finite value per planned joint (n,) [rad, rad/s, ... in the field's unit]."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be {n} numbers, got {value!r}") from None
    _joint_count(arr, n, what, joints)
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite numbers, got {arr.tolist()}")
    return arr


def limits(
    value: object, default: np.ndarray | None, n: int, what: str, joints: tuple[str, ...]
) -> np.ndarray:
    """Per-joint limits (n,), inf = none: True = ``default`` (URDF), False/None = none, else values."""
    if value is None or value is False or (isinstance(value, np.bool_) and not value):
        return np.full(n, np.inf)
    if value is True or isinstance(value, np.bool_):
        return np.full(n, np.inf) if default is None else np.asarray(default, dtype=float).copy()
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{what} must be True, False, a number or {n} numbers, got {value!r}"
        ) from None
    if arr.size == 1:
        arr = np.full(n, arr[0])
    _joint_count(arr, n, what, joints)
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise InvalidInputError(f"{what} must be > 0 (inf for no limit), got {arr.tolist()}")
    return arr


def point(value: object, what: str, size: int = 3) -> np.ndarray:
    """``size`` finite numbers (a point [m], an rpy [rad], ...)."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be {size} numbers, got {value!r}") from None
    if arr.size != size or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be {size} finite numbers, got {np.ravel(value).tolist()}")
    return arr


def within(arr: np.ndarray, bound: float, what: str, joints: tuple[str, ...], unit: str) -> np.ndarray:
    """``arr`` (n,) if every |value| <= ``bound`` [unit], else InvalidInputError naming the joint."""
    bad = np.flatnonzero(~(np.abs(arr) <= bound))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            f"{what}[{i}] = {arr[i]:.6g} {unit} for joint '{joints[i]}' is too large: "
            f"give values within +-{bound:g} {unit}"
        )
    return arr


MEMORY_CAP_BYTES = 16 * 2**30  # the limit where the machine's physical memory is unknown


def physical_memory_bytes() -> int:
    """The machine's physical memory [bytes] (os.sysconf), or MEMORY_CAP_BYTES if unknown."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return MEMORY_CAP_BYTES


def fits_in_memory(estimate_bytes: int, what: str, advice: str) -> None:
    """InvalidInputError if ``what`` would need more than the machine's memory (one line with both)."""
    limit = physical_memory_bytes()
    if estimate_bytes > limit:
        raise InvalidInputError(
            f"{what} would need about {estimate_bytes / 1e9:.3g} GB of memory; "
            f"this machine has {limit / 1e9:.3g} GB: {advice}"
        )
