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


def check_output_path(path: str | Path, what: str = "", probe: bool = False) -> Path:
    """``path`` if a file can be written there, else one-line InvalidInputError naming ``what``.

    Refused: an empty name, a name ending in a path separator, an existing directory, a
    folder that does not exist or is not a folder, a folder this process may not write in.
    ``probe`` also creates and removes a temporary file there (what the atomic writer will
    do), which catches what permissions do not tell (read-only file systems, /proc, root).
    """
    text = os.fspath(path)
    label = f"{what} '{text}'" if what else f"'{text}'"
    if not text.strip():
        raise InvalidInputError(f"{what or 'output'} file name is empty; give a file path")
    if text.endswith(("/", os.sep)) or Path(text).is_dir():
        raise InvalidInputError(f"cannot write {label}: it is a directory; give a file name")
    out = Path(text)
    directory = out.parent
    if not directory.exists():
        raise InvalidInputError(f"cannot write {label}: directory '{directory}' does not exist")
    if not directory.is_dir():
        raise InvalidInputError(f"cannot write {label}: '{directory}' is not a directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise InvalidInputError(f"cannot write {label}: no permission to write in '{directory}'")
    if probe:
        trial = directory / f".{out.name}.{secrets.token_hex(6)}.tmp"
        try:
            os.close(os.open(trial, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            os.unlink(trial)
        except OSError as exc:
            raise InvalidInputError(
                f"cannot write {label}: no file can be created in '{directory}' ({exc.strerror})"
            ) from None
    return out


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A fresh temporary file next to ``path``, renamed onto ``path`` if the block succeeds.

    For writers that want a file name (matplotlib's savefig, text writers): the target
    is never half-written, and on an error or an interrupt (Ctrl-C; SIGTERM while the CLI,
    which turns it into an exception, runs) the temporary file is removed. The file is
    created with the usual umask permissions, like ``open(path, "w")`` would.
    """
    path = check_output_path(path)
    directory = path.parent
    tmp = directory / f".{path.name}.{secrets.token_hex(6)}.tmp"
    try:  # created inside the try: a signal right after creation still removes it
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except OSError as exc:
            raise InvalidInputError(f"cannot write '{path}': {exc.strerror}") from None
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:  # a full disk, a file system gone read-only: one line, no traceback
        raise InvalidInputError(f"cannot write '{path}': {exc.strerror or exc}") from None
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
