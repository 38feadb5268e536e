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
    from planner.model.problem_toml import ProblemSpec, read_problem_file

    if Path(path).suffix.lower() == ".json":
        doc = read_json(path, "problem file")
        if isinstance(doc, dict) and doc.get("format") == PROBLEM_FORMAT:
            problem = Problem.from_dict(doc, path)
            fields = {f.name: getattr(problem, f.name) for f in dataclasses.fields(problem) if f.init}
            robot = fields.pop("robot")
            search = Problem.search_options(doc, path)  # terms = "auto": solve options
            return ProblemSpec(
                robot.source or robot.name, list(robot.joints), fields, search, source=path, loaded=robot
            )
    spec = read_problem_file(path)
    _check_method(spec)
    return spec


def _check_method(spec) -> None:
    """The file's ``method`` must name a solver: one line with the key, the value and the choices."""
    import difflib
    import json

    from planner.solvers.dispatch import METHODS

    method = spec.solver.get("method")
    names = {m.lower(): m for m in METHODS}
    if method is None or method.lower() in names:
        if method is not None:
            spec.solver["method"] = names[method.lower()]
        return
    close = difflib.get_close_matches(method.lower(), list(names), n=1, cutoff=0.6)
    hint = f" (did you mean '{names[close[0]]}'?)" if close else ""
    raise InvalidInputError(
        f"{spec.source}: method = {json.dumps(method)}: must be one of {', '.join(METHODS)}{hint}"
    )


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
