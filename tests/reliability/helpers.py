"""Helpers of the reliability tests: captured CLI runs, the one-line error check, leftovers."""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path


@dataclass
class Ran:
    """Exit code and captured output of one in-process command line."""

    returncode: int
    stdout: str
    stderr: str


def one_error_line(stderr: str) -> str:
    """The single line of a CLI error, checked to be exactly one 'fourier-plan: error: ...' line."""
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("fourier-plan: error: "), stderr
    return lines[0].removeprefix("fourier-plan: error: ")


def leftovers(folder: Path) -> list[str]:
    """Temporary files of the atomic writer left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def damaged(document: dict, change) -> dict:
    """A deep copy of ``document`` after ``change(copy)``."""
    doc = copy.deepcopy(document)
    change(doc)
    return doc


def write(path: Path, document: object) -> Path:
    """``document`` as JSON (NaN and Infinity literals allowed, as a damaged file may hold them)."""
    path.write_text(json.dumps(document, indent=1))
    return path
