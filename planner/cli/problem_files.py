"""``fourier-plan plan PROBLEM.toml [flags]``: a problem file, with command-line flags overriding it.

A TOML file (docs/problem-files.md), a JSON document with the same keys, or a problem
saved by ``Problem.save`` / ``plan --save-problem``. The file's solver options
(``method``, ``[solver]``) apply unless the command line gives them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from planner.exceptions import InvalidInputError

SUFFIXES = (".toml", ".json")


def is_problem_file(spec: str) -> bool:
    """True when the plan's first argument names a problem file rather than a robot."""
    return Path(spec).suffix.lower() in SUFFIXES


def read_spec(path: str):
    """The ProblemSpec of a TOML/JSON problem file, or of a saved Problem (JSON with its format tag)."""
    from planner._files import read_json
    from planner.model.problem import PROBLEM_FORMAT, Problem
    from planner.model.problem_file import ProblemSpec, read_problem_file

    if Path(path).suffix.lower() == ".json":
        doc = read_json(path, "problem file")
        if isinstance(doc, dict) and doc.get("format") == PROBLEM_FORMAT:
            problem = Problem.from_dict(doc, path)
            fields = {f.name: getattr(problem, f.name) for f in dataclasses.fields(problem) if f.init}
            robot = fields.pop("robot")
            return ProblemSpec(
                robot.source or robot.name, list(robot.joints), fields, source=path, loaded=robot
            )
    return read_problem_file(path)


def problem_from_file(path: str, overrides: dict, joints: str | None = None) -> tuple[object, dict]:
    """(Problem, solver options) of a problem file with ``overrides`` (Problem kwargs, SI) applied."""
    spec = read_spec(path)
    if joints:
        names = [j.strip() for j in joints.split(",") if j.strip()]
        if names != spec.joints:
            spec.joints, spec.loaded = names, None
    if "qf" in overrides and "goal" in spec.fields and "goal" not in overrides:
        raise InvalidInputError(f"--qf conflicts with the [goal] of {path}: give one final state")
    return spec.build(overrides), dict(spec.solver)
