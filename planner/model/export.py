"""Controller-ready exports: the closed form sampled at a fixed rate, as CSV, NPZ or ROS YAML.

The positions, velocities and accelerations are the closed form evaluated exactly at
t0, t0 + 1/rate, ..., with tf always the last time (no interpolation of the stored
samples); torques are recomputed there by RNEA on the robot the file names. Units:
[s], [rad], [rad/s], [rad/s^2], [N m] ([m], [m/s], [m/s^2], [N] for prismatic joints).

    csv   a comment line with units, a header row t,q_<joint>...,qd_<joint>...,qdd_<joint>...,
          tau_<joint>..., one row per time
    npz   arrays t (N,), q, qd, qdd, tau (N, n) and joint_names (n,)
    ros   YAML in the layout of trajectory_msgs/JointTrajectory: joint_names and points
          with positions, velocities, accelerations, effort, time_from_start {sec, nanosec}

Files are written to a temporary name and renamed: never half-written.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planner._files import atomic_path, write_text_atomic
from planner.exceptions import InvalidInputError

if TYPE_CHECKING:
    from planner.model.result import Result
    from robots import Robot

FORMATS = ("csv", "npz", "ros")
UNITS_LINE = (
    "# units: t [s], q [rad], qd [rad/s], qdd [rad/s^2], tau [N m] "
    "([m], [m/s], [m/s^2], [N] for prismatic joints)"
)
ON_GRID = 1e-9  # [s]: a final time this close to a grid time is that grid time


def sample_times(t0: float, tf: float, rate: float) -> np.ndarray:
    """t0, t0 + 1/rate, ... up to tf, with tf appended when it is not on the grid [s].

    Times are t0 + k / rate (not accumulated sums), so row k is exactly k / rate after t0;
    there are floor((tf - t0) rate) + 1 of them, plus one when tf is off the grid.
    """
    if isinstance(rate, bool) or not isinstance(rate, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"rate must be a number of samples per second > 0, got {rate!r}")
    if not (math.isfinite(rate) and rate > 0):
        raise InvalidInputError(f"rate must be a finite number of samples per second > 0, got {rate!r}")
    duration = float(tf) - float(t0)
    count = math.floor(duration * rate + ON_GRID * rate) + 1
    if count > 10_000_000:
        raise InvalidInputError(
            f"rate {rate:g} Hz over {duration:g} s gives {count} rows; at most 10,000,000 are allowed"
        )
    t = float(t0) + np.arange(count) / float(rate)
    if tf - t[-1] > ON_GRID:
        t = np.append(t, float(tf))
    else:
        t[-1] = float(tf)  # the grid time within ON_GRID of tf is tf itself
    return t


@dataclass(frozen=True)
class TrajectorySamples:
    """A trajectory sampled at times ``t`` (N,) [s]: q, qd, qdd, tau (N, n) in ``joint_names`` order."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    joint_names: tuple[str, ...]

    def __len__(self) -> int:
        return int(self.t.size)


def sample(result: Result, rate: float, robot: Robot | str | None = None) -> TrajectorySamples:
    """The closed form of ``result`` at ``rate`` [Hz] (see :func:`sample_times`), torques by RNEA.

    ``robot`` (a Robot or a spec) defaults to the robot the result names, with its joints.
    """
    robot = resolve_robot(result, robot)
    traj = result.trajectory
    t = sample_times(traj.t0, traj.tf, rate)
    q, qd, qdd = (traj(t, order) for order in range(3))
    tau = robot.inverse_dynamics(q, qd, qdd)
    return TrajectorySamples(t, q, qd, qdd, tau, tuple(result.joints))


def resolve_robot(result: Result, robot: Robot | str | None = None) -> Robot:
    """``robot``, or the result's robot loaded with its planned joints; the joints must match."""
    import robots

    if robot is None or isinstance(robot, str):
        spec = result.robot if robot is None else robot
        robot = robots.load(spec, joints=list(result.joints))
    if tuple(robot.joints) != tuple(result.joints):
        raise InvalidInputError(
            f"robot joints ({', '.join(robot.joints)}) differ from the trajectory's "
            f"({', '.join(result.joints)})"
        )
    return robot


def to_csv(samples: TrajectorySamples) -> str:
    """CSV text: units comment, header row, one row per time (full float precision)."""
    names = samples.joint_names
    header = ["t"] + [f"{kind}_{j}" for kind in ("q", "qd", "qdd", "tau") for j in names]
    table = np.column_stack([samples.t, samples.q, samples.qd, samples.qdd, samples.tau])
    out = io.StringIO()
    out.write(UNITS_LINE + "\n")
    out.write(",".join(header) + "\n")
    np.savetxt(out, table, delimiter=",", fmt="%.17g")
    return out.getvalue()


def _yaml_float(v: float) -> str:
    """A float as YAML 1.1 and 1.2 both read it back exactly (repr, with '.0' before a bare exponent)."""
    if not math.isfinite(v):
        return ".nan" if math.isnan(v) else (".inf" if v > 0 else "-.inf")
    text = repr(float(v))
    mantissa, e, exponent = text.partition("e")
    if e and "." not in mantissa:
        mantissa += ".0"
    if e and exponent[0] not in "+-":
        exponent = "+" + exponent
    return mantissa + ("e" + exponent if e else "")


def _yaml_list(values: np.ndarray) -> str:
    return "[" + ", ".join(_yaml_float(v) for v in values) + "]"


def to_ros(samples: TrajectorySamples) -> str:
    """YAML text of a trajectory_msgs/JointTrajectory (time_from_start relative to t0).

    Written directly (flow-style lists, full float precision): PyYAML's pure-Python
    emitter takes seconds for a 1 kHz export.
    """
    t0 = float(samples.t[0])
    names = ", ".join(json.dumps(j) for j in samples.joint_names)
    lines = [
        "# trajectory_msgs/JointTrajectory; " + UNITS_LINE[2:],
        "header:",
        "  stamp: {sec: 0, nanosec: 0}",
        "  frame_id: ''",
        f"joint_names: [{names}]",
        "points:",
    ]
    for k in range(len(samples)):
        sec, nanosec = _duration(float(samples.t[k]) - t0)
        lines += [
            f"- positions: {_yaml_list(samples.q[k])}",
            f"  velocities: {_yaml_list(samples.qd[k])}",
            f"  accelerations: {_yaml_list(samples.qdd[k])}",
            f"  effort: {_yaml_list(samples.tau[k])}",
            f"  time_from_start: {{sec: {sec}, nanosec: {nanosec}}}",
        ]
    return "\n".join(lines) + "\n"


def _duration(seconds: float) -> tuple[int, int]:
    """builtin_interfaces/Duration (sec, nanosec) of a non-negative time [s], rounded to 1 ns."""
    total = round(seconds * 1e9)
    return int(total // 1_000_000_000), int(total % 1_000_000_000)


def write(samples: TrajectorySamples, path: str | Path, fmt: str | None = None) -> Path:
    """Write ``samples`` to ``path`` as ``fmt`` (default: from the suffix .csv, .npz, .yaml), atomically."""
    path = Path(path)
    fmt = export_format(path, fmt)
    if fmt == "csv":
        write_text_atomic(to_csv(samples), path)
    elif fmt == "ros":
        write_text_atomic(to_ros(samples), path)
    else:
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:  # a file object: numpy adds no suffix
            np.savez(
                fh, t=samples.t, q=samples.q, qd=samples.qd, qdd=samples.qdd, tau=samples.tau,
                joint_names=np.array(samples.joint_names, dtype=str),
            )  # fmt: skip
    return path


def export_format(path: str | Path, fmt: str | None) -> str:
    """The export format: ``fmt`` if given (checked), else from the file suffix."""
    if fmt is None:
        suffix = Path(path).suffix.lower()
        fmt = {".csv": "csv", ".npz": "npz", ".yaml": "ros", ".yml": "ros"}.get(suffix)
        if fmt is None:
            raise InvalidInputError(
                f"cannot tell the export format of '{path}': give format csv, npz or ros "
                "(or a .csv, .npz, .yaml file name)"
            )
    if fmt not in FORMATS:
        raise InvalidInputError(f"unknown export format {fmt!r}; allowed: {', '.join(FORMATS)}")
    return fmt


def export(
    result: Result, path: str | Path, rate: float, fmt: str | None = None, robot: Robot | str | None = None
) -> TrajectorySamples:
    """Sample ``result`` at ``rate`` [Hz] and write it to ``path`` (csv, npz or ros); returns the samples."""
    fmt = export_format(path, fmt)
    samples = sample(result, rate, robot)
    write(samples, path, fmt)
    return samples
