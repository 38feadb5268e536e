"""Low-level file handling shared by every format: JSON reading, atomic writes, JSON conversion.

Layer 0: imports only numpy and :mod:`planner.exceptions`. The formats themselves (trajectory
and problem files) live beside the classes they serialise (:mod:`planner.model`).
"""

from __future__ import annotations

import json
import math
import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from planner.exceptions import InvalidInputError


def to_json(value: Any) -> Any:
    """JSON-safe copy: arrays to lists, non-finite floats to None (null)."""
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, str):
        return str(value)  # a str-valued enum (planner.model.result.Status) as its plain string
    return value


def inf_for_null(value: Any) -> Any:
    """null (a non-finite number when saved) back to +inf, element-wise."""
    if value is None:
        return np.inf
    if isinstance(value, list):
        return [inf_for_null(v) for v in value]
    return value


def read_json(path: str | Path, what: str) -> object:
    """Parsed JSON of ``path``, or InvalidInputError naming ``what`` when missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{what} '{path}' does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{what} '{path}' is not valid JSON: {exc}") from None


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A fresh temporary file next to ``path``, renamed onto ``path`` if the block succeeds.

    For writers that want a file name (matplotlib's savefig, text writers): the target
    is never half-written, and on error the temporary file is removed. The file is
    created with the usual umask permissions, like ``open(path, "w")`` would.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise InvalidInputError(f"cannot write '{path}': directory '{directory}' does not exist")
    if path.is_dir():
        raise InvalidInputError(f"cannot write '{path}': it is a directory")
    tmp = directory / f".{path.name}.{secrets.token_hex(6)}.tmp"
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as exc:
        raise InvalidInputError(f"cannot write '{path}': {exc.strerror}") from None
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text_atomic(text: str, path: str | Path) -> None:
    """Write UTF-8 text to ``path`` through a temporary file and a rename."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json_atomic(document: dict, path: str | Path) -> None:
    """Write JSON to ``path`` through a temporary file and a rename: never half-written."""
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"  # fails before any file exists
    write_text_atomic(text, path)
