"""The one validating reader of the files the tools read: trajectory, problem and obstacle files.

A :class:`Document` is the parsed JSON object of one file; every value is taken from it
through a typed accessor that checks the key is there, has the JSON type allowed (a
number is a JSON number, never a string or a bool), the length or shape allowed and only
finite values, and otherwise raises one :class:`InvalidInputError` line naming the file,
the key and what is allowed::

    trajectory file 'plan.json': 'tf' must be a finite number > t0 = 0 [s], got nan
    trajectory file 'plan.json' lacks 'cost' (a finite number or null)

Nested objects are read through :meth:`Document.section` / :meth:`Document.entry`, whose
keys are named by their full path ('parameters.q0', 'obstacles[2].radius').
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from planner._files import read_json
from planner.exceptions import InvalidInputError

_MISSING = object()
SHOWN_CHARS = 60  # a bad value is quoted in a message up to this many characters


def shown(value: object) -> str:
    """A short one-line repr of a bad value for a message."""
    text = repr(value)
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 5] + " ...]"


def is_number(value: object) -> bool:
    """True for a JSON number (int or float), not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _nested(value: object, shape: Sequence[int | None], null: bool, at: str, top: bool = True) -> str | None:
    """Why ``value`` is not nested lists of numbers of ``shape`` (None: any length), or None."""
    where = "" if top else f" at {at}"
    if not shape:
        return None if is_number(value) or (null and value is None) else f"{shown(value)}{where}"
    if not isinstance(value, list):
        return f"{shown(value)}{where}"
    if shape[0] is not None and len(value) != shape[0]:
        return f"{len(value)} value(s){where}"
    for i, item in enumerate(value):
        why = _nested(item, shape[1:], null, f"{at}[{i}]", top=False)
        if why is not None:
            return why
    return None


def _shape_text(shape: Sequence[int | None]) -> str:
    """'3 finite numbers', '101 rows of 2 finite numbers', 'a list of finite numbers'."""
    count = "a list of" if shape[-1] is None else f"{shape[-1]}"
    text = f"{count} finite number{'' if shape[-1] == 1 else 's'}"
    if len(shape) == 2:
        rows = "rows" if shape[0] is None else f"{shape[0]} rows"
        text = f"{rows} of {text}"
    return text


class Document:
    """One JSON object of a file (``what`` 'trajectory file' at ``path``), read key by key."""

    def __init__(self, data: object, what: str, path: str | Path, prefix: str = "") -> None:
        if not isinstance(data, dict):
            where = f"'{prefix[:-1]}'" if prefix else "its top level"
            raise InvalidInputError(f"{what} '{path}': {where} must be a JSON object, got {shown(data)}")
        self.data, self.what, self.path, self.prefix = data, what, path, prefix

    @classmethod
    def read(cls, path: str | Path, what: str, fmt: str, version: int) -> Document:
        """The checked top-level object of the file at ``path``: its 'format' and 'version'."""
        return cls.of(read_json(path, what), what, path, fmt, version)

    @classmethod
    def of(cls, data: object, what: str, path: str | Path, fmt: str, version: int) -> Document:
        """A parsed document whose 'format' must be ``fmt`` and 'version' ``version``."""
        if not isinstance(data, dict) or data.get("format") != fmt:
            raise InvalidInputError(f"'{path}' is not a {fmt} file (its 'format' must be {fmt!r})")
        if data.get("version") != version:
            raise InvalidInputError(
                f"'{path}' has version {shown(data.get('version'))}; this library reads {version}"
            )
        return cls(data, what, path)

    # -- messages --------------------------------------------------------------------------
    def where(self, key: str | int) -> str:
        """The full name of ``key``: 'parameters.q0', 'obstacles[2]'."""
        if isinstance(key, int):
            return f"{self.prefix.rstrip('.')}[{key}]"
        return f"{self.prefix}{key}"

    def invalid(self, message: str) -> InvalidInputError:
        """An error about this file: "{what} '{path}': {message}"."""
        return InvalidInputError(f"{self.what} '{self.path}': {message}")

    def error(self, key: str, allowed: str, got: str) -> InvalidInputError:
        """'{key}' must be {allowed}, got {got}."""
        return self.invalid(f"'{self.where(key)}' must be {allowed}, got {got}")

    def __contains__(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, allowed: str, default: object = _MISSING) -> object:
        """The value at ``key``, ``default`` when absent, else an error saying what belongs there."""
        if key in self.data:
            return self.data[key]
        if default is not _MISSING:
            return default
        raise InvalidInputError(f"{self.what} '{self.path}' lacks '{self.where(key)}' ({allowed})")

    # -- scalars ---------------------------------------------------------------------------
    def number(
        self,
        key: str,
        *,
        above: float | None = None,
        at_least: float | None = None,
        bound: str = "",
        unit: str = "",
        null: object = _MISSING,
        default: object = _MISSING,
    ) -> float:
        """A finite JSON number (``> above``, ``>= at_least``); null gives ``null`` if allowed.

        ``bound`` describes the bound in messages (default " > above" / " >= at_least").
        """
        if not bound:
            bound = (
                f" > {above:g}"
                if above is not None
                else (f" >= {at_least:g}" if at_least is not None else "")
            )
        allowed = f"a finite number{bound}{unit}" + (" or null" if null is not _MISSING else "")
        value = self.raw(key, allowed, default)
        if value is None and null is not _MISSING:
            return null  # type: ignore[return-value]
        if value is default and default is not _MISSING:
            return value  # type: ignore[return-value]
        ok = is_number(value) and math.isfinite(value)  # type: ignore[arg-type]
        ok = ok and (above is None or value > above) and (at_least is None or value >= at_least)  # type: ignore[operator]
        if not ok:
            raise self.error(key, allowed, shown(value))
        return float(value)  # type: ignore[arg-type]

    def whole(self, key: str, minimum: int = 0, default: object = _MISSING, detail: str = "") -> int:
        """A JSON whole number >= ``minimum`` (``detail`` replaces that part of the message)."""
        allowed = f"a whole number{detail or f' >= {minimum}'}"
        value = self.raw(key, allowed, default)
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= minimum):
            raise self.error(key, allowed, shown(value))
        return value

    def flag(self, key: str, default: object = _MISSING) -> bool:
        """JSON true or false."""
        value = self.raw(key, "true or false", default)
        if not isinstance(value, bool):
            raise self.error(key, "true or false", shown(value))
        return value

    def text(
        self, key: str, default: object = _MISSING, null: bool = False, empty: bool = False
    ) -> str | None:
        """A JSON string, non-empty unless ``empty`` (or null when ``null``)."""
        allowed = ("a string" if empty else "a non-empty string") + (" or null" if null else "")
        value = self.raw(key, allowed, default)
        if value is None and null:
            return None
        if not isinstance(value, str) or not (value or empty):
            raise self.error(key, allowed, shown(value))
        return value

    def names(self, key: str, what: str = "names") -> tuple[str, ...]:
        """A non-empty list of distinct non-empty strings (joint names, ...)."""
        allowed = f"a non-empty list of distinct {what}"
        value = self.raw(key, allowed)
        ok = isinstance(value, list) and value and all(isinstance(v, str) and v for v in value)
        if not ok or len(set(value)) != len(value):  # type: ignore[arg-type]
            raise self.error(key, allowed, shown(value))
        return tuple(value)  # type: ignore[arg-type]

    # -- arrays ----------------------------------------------------------------------------
    def array(
        self,
        key: str,
        shape: Sequence[int | None],
        note: str = "",
        *,
        null: float | None = None,
        default: object = _MISSING,
    ) -> np.ndarray:
        """Nested lists of finite numbers of ``shape`` (None: any length) as a float array.

        ``null`` (e.g. ``inf``) is what a JSON null element stands for; without it null is
        refused. ``note`` adds to the message, e.g. " (one per joint: joint1, joint2)".
        """
        allowed = _shape_text(shape) + (", null for none" if null is not None else "") + note
        value = self.raw(key, allowed, default)
        if value is default and default is not _MISSING:
            return np.asarray(value, dtype=float)
        why = _nested(value, shape, null is not None, self.where(key))
        if why is not None:
            raise self.error(key, allowed, why)
        nulls = np.array(_nulls(value), dtype=bool).reshape(-1)
        flat = [null if v is None else v for v in _flat(value)]
        arr = np.array(flat, dtype=float).reshape(np.shape(_nulls(value)))
        bad = ~np.isfinite(arr.reshape(-1)) & ~nulls
        if bad.any():
            raise self.error(key, allowed, repr(float(arr.reshape(-1)[bad][0])))
        return arr

    def numbers(self, key: str, null: float | None = None, default: object = _MISSING) -> dict[str, float]:
        """An object of finite numbers by name ({"effort": 1.5}); null gives ``null`` if allowed."""
        allowed = "an object of finite numbers" + (" (null for none)" if null is not None else "")
        value = self.raw(key, allowed, default)
        if not isinstance(value, dict):
            raise self.error(key, allowed, shown(value))
        out = {}
        for name, v in value.items():
            if v is None and null is not None:
                out[name] = null
            elif is_number(v) and math.isfinite(v):
                out[name] = float(v)
            else:
                raise self.error(
                    f"{key}.{name}", "a finite number" + (" or null" if null is not None else ""), shown(v)
                )
        return out

    # -- nesting ---------------------------------------------------------------------------
    def section(self, key: str, default: object = _MISSING) -> Document:
        """The JSON object at ``key`` as a Document whose keys are named '{key}.{sub}'."""
        value = self.raw(key, "a JSON object", default)
        return Document(value, self.what, self.path, f"{self.prefix}{key}.")

    def items(self, key: str, default: object = _MISSING) -> list:
        """The JSON list at ``key``."""
        value = self.raw(key, "a list", default)
        if not isinstance(value, list):
            raise self.error(key, "a list", shown(value))
        return value

    def entry(self, key: str, index: int, value: object) -> Document:
        """Element ``index`` of the list at ``key``, a JSON object named '{key}[{index}]'."""
        return Document(value, self.what, self.path, f"{self.prefix}{key}[{index}].")


def _nulls(value: object) -> object:
    """The nesting of ``value`` with True where it holds a JSON null."""
    if isinstance(value, list):
        return [_nulls(v) for v in value]
    return value is None


def _flat(value: object) -> list:
    """The leaves of nested lists, in order."""
    if isinstance(value, list):
        return [leaf for v in value for leaf in _flat(v)]
    return [value]
