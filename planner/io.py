"""JSON trajectory files: save a Result, load it back exactly.

Schema (version 1), units radians / seconds / newton metres ([m], [N] for prismatic
joints); every per-joint list is in ``joints`` order:

    format        "fourier-planner trajectory"
    version       1
    robot         robot spec: "two-link", an example-robot-data name or a URDF path
    joints        planned joint names (n)
    t0, tf        initial and final time [s]
    cost          performance index at the solution (effort: [N^2 m^2 s])
    initial_cost  the cubic initial guess's cost
    success, status, message, method, iterations, evaluations, solve_time_s
    cost_terms    {name: value}; margins: {constraint: worst margin on the dense grid}
    parameters    closed form: terms K, q0 qd0 qdd0 qf qdf qddf (n each), a b (n x K)
    t             N sample times [s]
    q qd qdd tau  N rows of n values: [rad], [rad/s], [rad/s^2], [N m]
    extra         free-form additions (e.g. simulated motion), may be absent

Loading rebuilds the closed-form trajectory from ``parameters``, so it is reproduced
exactly at any time, not only at the samples. Non-finite numbers are written as null.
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

from planner.basis import Trajectory
from planner.exceptions import InvalidInputError
from planner.result import Result

FORMAT = "fourier-planner trajectory"
VERSION = 1


def _clean(value: Any) -> Any:
    """JSON-safe copy: arrays to lists, non-finite floats to None."""
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def result_to_dict(result: Result) -> dict:
    """The JSON document of a Result (see the module docstring for the schema)."""
    tr = result.trajectory
    return _clean(
        {
            "format": FORMAT,
            "version": VERSION,
            "robot": result.robot,
            "joints": list(result.joints),
            "t0": tr.t0,
            "tf": tr.tf,
            "cost": result.cost,
            "initial_cost": result.initial_cost,
            "success": result.success,
            "status": result.status,
            "message": result.message,
            "method": result.method,
            "iterations": result.nit,
            "evaluations": result.nfev,
            "solve_time_s": result.solve_time_s,
            "cost_terms": result.cost_terms,
            "margins": result.margins,
            "parameters": {
                "terms": tr.terms,
                "q0": tr.q0,
                "qd0": tr.qd0,
                "qdd0": tr.qdd0,
                "qf": tr.qf,
                "qdf": tr.qdf,
                "qddf": tr.qddf,
                "a": np.asarray(tr.a).reshape(tr.n, tr.terms),
                "b": np.asarray(tr.b).reshape(tr.n, tr.terms),
            },
            "t": result.t,
            "q": result.q,
            "qd": result.qd,
            "qdd": result.qdd,
            "tau": result.tau,
            "x": result.x,
            "extra": result.extra,
        }
    )


def write_json_atomic(document: dict, path: str | Path) -> None:
    """Write JSON to ``path`` through a temporary file and a rename: never half-written."""
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"  # fails before any file exists
    write_text_atomic(text, path)


def save_result(result: Result, path: str | Path) -> None:
    """Save a Result as a JSON trajectory file, atomically."""
    write_json_atomic(result_to_dict(result), path)


def _array(doc: dict, key: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.array(doc[key], dtype=float)  # null (non-finite) reads back as nan
    except KeyError:
        raise InvalidInputError(f"trajectory file lacks '{key}'") from None
    except (TypeError, ValueError):
        raise InvalidInputError(f"trajectory file field '{key}' is not numeric") from None
    if shape is not None and arr.shape != shape:
        raise InvalidInputError(f"trajectory file field '{key}' has shape {arr.shape}, expected {shape}")
    return arr


def trajectory_from_dict(doc: dict) -> Trajectory:
    """The closed-form Trajectory of a trajectory document."""
    try:
        par = doc["parameters"]
        n, K = len(doc["joints"]), int(par["terms"])
        t0, tf = float(doc["t0"]), float(doc["tf"])
    except (KeyError, TypeError, ValueError):
        raise InvalidInputError("trajectory file lacks joints, t0, tf or parameters.terms") from None
    vecs = {k: _array(par, k, (n,)) for k in ("q0", "qd0", "qdd0", "qf", "qdf", "qddf")}
    a = _array(par, "a").reshape(n, K)
    b = _array(par, "b").reshape(n, K)
    return Trajectory(
        t0, tf, vecs["q0"], vecs["qd0"], vecs["qdd0"], vecs["qf"], vecs["qdf"], vecs["qddf"], a, b
    )


def read_json(path: str | Path, what: str) -> object:
    """Parsed JSON of ``path``, or InvalidInputError naming ``what`` when missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{what} '{path}' does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{what} '{path}' is not valid JSON: {exc}") from None


def load_document(path: str | Path) -> dict:
    """Read and check the JSON of a trajectory file."""
    doc = read_json(path, "trajectory file")
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InvalidInputError(f"'{path}' is not a fourier-planner trajectory file")
    if doc.get("version") != VERSION:
        raise InvalidInputError(f"'{path}' has version {doc.get('version')!r}; this library reads {VERSION}")
    return doc


def load_result(path: str | Path) -> Result:
    """Load a JSON trajectory file back into a Result with its exact closed form."""
    doc = load_document(path)
    traj = trajectory_from_dict(doc)
    n = traj.n

    def rows(key: str) -> np.ndarray:
        arr = _array(doc, key)
        return arr.reshape(-1, n)

    margins = {k: (np.inf if v is None else float(v)) for k, v in doc.get("margins", {}).items()}
    return Result(
        robot=doc["robot"],
        joints=tuple(doc["joints"]),
        trajectory=traj,
        cost=float(doc["cost"]),
        initial_cost=float(doc["initial_cost"]),
        success=bool(doc["success"]),
        status=str(doc["status"]),
        message=str(doc.get("message", "")),
        method=str(doc.get("method", "")),
        nit=int(doc.get("iterations", 0)),
        nfev=int(doc.get("evaluations", 0)),
        solve_time_s=float(doc.get("solve_time_s", 0.0)),
        x=np.asarray(doc.get("x", []), dtype=float),
        t=_array(doc, "t"),
        q=rows("q"),
        qd=rows("qd"),
        qdd=rows("qdd"),
        tau=rows("tau"),
        cost_terms={k: float(v) for k, v in doc.get("cost_terms", {}).items()},
        margins=margins,
        extra=dict(doc.get("extra", {})),
    )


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


PROBLEM_FORMAT = "fourier-planner problem"
_LIMIT_FIELDS = ("torque_limits", "velocity_limits", "accel_limits", "jerk_limits")


def problem_to_dict(problem) -> dict:
    """JSON document of a validated Problem: robot spec and joints plus every field.

    Non-finite numbers (an unlimited joint, an open tf range) are written as null and
    read back as +inf, so a saved failing case replays exactly.
    """
    p = problem
    via = [
        {"time": v.time, "q": v.q, "target": None if v.target is None else v.target.to_dict()}
        for v in p.via_points
    ]
    return _clean(
        {
            "format": PROBLEM_FORMAT,
            "version": VERSION,
            "robot": p.robot.source or p.robot.name,
            "joints": list(p.robot.joints),
            "locked_configuration": p.robot.locked_configuration,
            **{k: getattr(p, k) for k in ("q0", "qf", "qd0", "qdf", "qdd0", "qddf", "tf", "tf_range", "t0")},
            **{k: getattr(p, k) for k in ("terms", "samples", "state_box", "position_limits", "weights")},
            **{k: getattr(p, k) for k in ("accel_weight", "time_weight", "check_factor", *_LIMIT_FIELDS)},
            "obstacles": [o.to_dict() for o in p.obstacles],
            "clearance": p.clearance,
            "self_collision": [list(pair) for pair in p.self_collision],
            "goal": None if p.goal is None else p.goal.to_dict(),
            "posture": p.posture,
            "posture_weight": p.posture_weight,
            "via_points": via,
        }
    )


def save_problem(problem, path: str | Path) -> None:
    """Save a Problem as JSON, atomically (load it back with :func:`load_problem`)."""
    write_json_atomic(problem_to_dict(problem), path)


def _inf_for_null(value):
    """null (a non-finite number when saved) back to +inf, element-wise."""
    if value is None:
        return np.inf
    if isinstance(value, list):
        return [_inf_for_null(v) for v in value]
    return value


def load_problem(path: str | Path):
    """Read a Problem saved by :func:`save_problem`, reloading its robot by spec."""
    import robots
    from planner.goals import FrameTarget, ViaPoint
    from planner.obstacles import obstacle_from_dict
    from planner.problem import Problem

    doc = read_json(path, "problem file")
    if not isinstance(doc, dict) or doc.get("format") != PROBLEM_FORMAT:
        raise InvalidInputError(f"'{path}' is not a fourier-planner problem file")
    try:
        robot = robots.load(doc["robot"], joints=doc["joints"], reference=doc["locked_configuration"])
        fields = {k: doc[k] for k in ("q0", "qf", "qd0", "qdf", "qdd0", "qddf", "tf", "t0", "terms")}
        fields.update({k: doc[k] for k in ("samples", "state_box", "position_limits", "weights")})
        fields.update({k: doc[k] for k in ("accel_weight", "time_weight", "check_factor", "clearance")})
        fields.update({k: doc[k] for k in ("posture", "posture_weight")})
        fields.update({k: None if doc[k] is None else _inf_for_null(doc[k]) for k in _LIMIT_FIELDS})
        if doc["tf_range"] is not None:
            fields["tf_range"] = tuple(_inf_for_null(doc["tf_range"]))
        goal = doc["goal"]
        fields["goal"] = None if goal is None else FrameTarget(**goal)
        fields["obstacles"] = [obstacle_from_dict(o) for o in doc["obstacles"]]
        fields["self_collision"] = [tuple(pair) for pair in doc["self_collision"]]
        fields["via_points"] = [
            ViaPoint(v["time"], q=v["q"], target=None if v["target"] is None else FrameTarget(**v["target"]))
            for v in doc["via_points"]
        ]
    except (KeyError, TypeError) as exc:
        raise InvalidInputError(f"problem file '{path}' lacks or mistypes a field: {exc}") from None
    return Problem(robot, **fields)
