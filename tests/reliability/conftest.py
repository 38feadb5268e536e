"""Shared real inputs for the bad-input and fault tests: a solved plan, its problem, obstacles.

Every file is written by the library itself (a real two-link solve), so the damaged
variants the tests make differ from a real file in one place only.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import robots
from planner import Problem, solve
from planner.cli import main
from tests.reliability.helpers import Ran

SAMPLES = 25  # the K rule: 8 (K + 1) + 1 at K = 2
OBSTACLES = [
    {"type": "sphere", "center": [2.0, 2.0, 0.0], "radius": 0.1},
    {"type": "box", "center": [-2.0, 2.0, 0.0], "size": [0.2, 0.2, 0.2], "rpy": [0.0, 0.0, 0.3]},
    {"type": "capsule", "a": [2.0, -2.0, 0.0], "b": [2.0, -2.0, 0.5], "radius": 0.1},
]


@pytest.fixture(scope="session")
def files(tmp_path_factory) -> Path:
    """A folder with plan.json (a real solve), problem.json and obstacles.json."""
    folder = tmp_path_factory.mktemp("reliability")
    problem = Problem(robots.load("two-link"), np.radians([0.0, 30.0]), np.radians([120.0, 60.0]),
                      terms=2, samples=SAMPLES)  # fmt: skip
    result = solve(problem)
    assert result.success, result.message
    result.extra["obstacles"] = OBSTACLES
    result.save(folder / "plan.json")
    problem.save(folder / "problem.json")
    (folder / "obstacles.json").write_text(json.dumps(OBSTACLES))
    return folder


@pytest.fixture
def run(capsys):
    """``run(*args)``: planner.cli.main in-process, like the command line (argparse exits too)."""

    def call(*args: object) -> Ran:
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 1
        out = capsys.readouterr()
        return Ran(code, out.out, out.err)

    return call
