"""Checked values of a TOML/JSON problem document: each error one line naming the key path.

``bad(path, value, allowed)`` is the message every check uses: "limits.velocity = [1, 2]:
has 2 values; must be ...". Used by :mod:`planner.model.problem_toml`.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Mapping

from planner.exceptions import InvalidInputError


def show(value: object) -> str:
    """A value as the file would spell it, cut short."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = json.dumps(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show(v) for v in value) + "]"
    elif isinstance(value, Mapping):
        text = "{" + ", ".join(f"{k} = {show(v)}" for k, v in value.items()) + "}"
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def bad(path: str, value: object, allowed: str) -> InvalidInputError:
    count = ""
    if isinstance(value, list) and value and all(is_number(v) for v in value):
        count = f"has {len(value)} value{'s' if len(value) != 1 else ''}; "
    return InvalidInputError(f"{path} = {show(value)}: {count}must be {allowed}")


def check_keys(table: Mapping, allowed: tuple[str, ...], where: str) -> None:
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            path = f"{where}.{key}" if where else str(key)
            raise InvalidInputError(f"unknown key '{path}'{hint}; allowed here: {', '.join(allowed)}")


def is_number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def number(v: object, path: str, *, lo: float | None = None, strict: bool = False, unit: str = "") -> float:
    bound = "" if lo is None else (f" > {lo:g}" if strict else f" >= {lo:g}")
    allowed = f"a finite number{bound}{f' [{unit}]' if unit else ''}"
    if not is_number(v) or not math.isfinite(v):
        raise bad(path, v, allowed)
    if lo is not None and (v <= lo if strict else v < lo):
        raise bad(path, v, allowed)
    return float(v)


def whole(v: object, path: str, lo: int, odd: bool = False) -> int:
    allowed = f"{'an odd' if odd else 'a'} whole number >= {lo}"
    if not isinstance(v, int) or isinstance(v, bool) or v < lo or (odd and v % 2 == 0):
        raise bad(path, v, allowed)
    return int(v)


def boolean(v: object, path: str) -> bool:
    if not isinstance(v, bool):
        raise bad(path, v, "true or false")
    return v


def string(v: object, path: str, what: str = "a string") -> str:
    if not isinstance(v, str) or not v:
        raise bad(path, v, what)
    return v


def numbers(v: object, path: str, size: int, allowed: str, finite: bool = True) -> list[float]:
    if not isinstance(v, list) or len(v) != size or not all(is_number(x) for x in v):
        raise bad(path, v, allowed)
    if finite and not all(math.isfinite(x) for x in v):
        raise bad(path, v, allowed)
    return [float(x) for x in v]
