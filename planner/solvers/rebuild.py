"""A worker's problems, rebuilt from their documents, with each robot loaded once per process.

Problems travel to worker processes as their documents (``Problem.to_dict``, a kB)
and are rebuilt where they are solved. Loading the robot is most of that (ur5 10 ms,
its meshes another second when collision checks need them: :mod:`robots.geometry`),
and a batch of moves of one arm, or the starts of one move, would pay it for every
problem; here a process loads each robot once
(:func:`cached_robot`, keyed by the document's robot spec and, for a URDF file, the
file's size and modification time, so an edited file is read again) and each
problem once (:func:`problem_of`). Problems built on one Robot share it, as they
do when a user loads a robot once and plans many moves with it.
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from typing import TYPE_CHECKING

from planner.model.problem import Problem

if TYPE_CHECKING:
    from robots import Robot

ROBOTS_KEPT = 8  # robots a process keeps loaded
PROBLEMS_KEPT = 16  # rebuilt problems a process keeps


def _file_signature(spec: str) -> tuple[int, int] | None:
    """(size, mtime_ns) of the URDF file ``spec`` names, None for a built-in or example-robot-data name."""
    try:
        info = os.stat(spec)
    except (OSError, ValueError):
        return None
    return (info.st_size, info.st_mtime_ns)


@lru_cache(maxsize=ROBOTS_KEPT)
def _robot(key: str, signature: tuple[int, int] | None) -> Robot:
    import robots

    return robots.load(**json.loads(key))


def cached_robot(spec: str, joints: list[str] | None = None, reference=None) -> Robot:
    """``robots.load(spec, joints, reference=reference)``, loaded once per process (module docstring)."""
    ref = None if reference is None else [float(v) for v in reference]
    key = json.dumps({"spec": spec, "joints": joints, "reference": ref}, sort_keys=True)
    return _robot(key, _file_signature(spec))


@lru_cache(maxsize=PROBLEMS_KEPT)
def _problem(text: str) -> Problem:
    return Problem.from_dict(json.loads(text), load_robot=cached_robot)


def problem_of(document: dict) -> Problem:
    """The Problem of ``document`` (a ``Problem.to_dict``), rebuilt once per process."""
    return _problem(json.dumps(document, sort_keys=True))
