"""The public file API, a thin facade: trajectory files, problem files and the JSON helpers.

The formats live beside the classes they serialise (:mod:`planner.model.result` for the
trajectory file and its schema, :mod:`planner.model.problem` for the problem file); the
low-level reading and atomic writing is :mod:`planner._files`. This module only
re-exports them under their long-standing names.
"""

from __future__ import annotations

from pathlib import Path

from planner._files import atomic_path, read_json, to_json, write_json_atomic, write_text_atomic
from planner.model.problem import LIMIT_FIELDS, PROBLEM_FORMAT, Problem
from planner.model.result import FORMAT, VERSION, Result, load_document, trajectory_from_dict

__all__ = [
    "FORMAT",
    "LIMIT_FIELDS",
    "PROBLEM_FORMAT",
    "VERSION",
    "atomic_path",
    "export",
    "load_document",
    "load_problem",
    "load_result",
    "problem_to_dict",
    "read_json",
    "result_to_dict",
    "save_problem",
    "save_result",
    "to_json",
    "trajectory_from_dict",
    "write_json_atomic",
    "write_text_atomic",
]


def export(result: Result, path: str | Path, rate: float, fmt: str | None = None, robot=None):
    """Sample ``result`` at ``rate`` [Hz] and write csv, npz or ros YAML (:mod:`planner.model.export`)."""
    from planner.model.export import export as _export

    return _export(result, path, rate, fmt=fmt, robot=robot)


def result_to_dict(result: Result) -> dict:
    """The JSON document of a Result (:meth:`planner.Result.to_dict`)."""
    return result.to_dict()


def save_result(result: Result, path: str | Path) -> None:
    """Save a Result as a JSON trajectory file, atomically."""
    result.save(path)


def load_result(path: str | Path) -> Result:
    """Load a JSON trajectory file back into a Result with its exact closed form."""
    return Result.load(path)


def problem_to_dict(problem: Problem) -> dict:
    """JSON document of a validated Problem (:meth:`planner.Problem.to_dict`)."""
    return problem.to_dict()


def save_problem(problem: Problem, path: str | Path) -> None:
    """Save a Problem as JSON, atomically (load it back with :func:`load_problem`)."""
    problem.save(path)


def load_problem(path: str | Path) -> Problem:
    """Read a Problem saved by :func:`save_problem`, reloading its robot by spec."""
    return Problem.load(path)
