"""Reading URDF files: one-line parse errors and the mimic joints a planner cannot honour.

urdfdom (the parser inside Pinocchio) reports what is wrong by printing "Error: ..." lines
to the process's stderr and then raising a bare "does not contain a valid URDF model";
:func:`build_model` keeps those lines off the terminal and puts the parser's first reason
into one :class:`RobotLoadError` line instead.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

from planner.exceptions import RobotLoadError

T = TypeVar("T")
_XML_ERROR = re.compile(r"Error=(\w+) ErrorID=\d+ \(0x[0-9a-fA-F]+\) Line number=(\d+)(?::\s*(.*))?")


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Collect the lines C/C++ code writes to file descriptor 2 while the block runs."""
    lines: list[str] = []
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all (a daemon): nothing to keep off the terminal
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode("utf-8", errors="replace").splitlines())


def parser_reason(lines: list[str]) -> str | None:
    """The first "Error: ..." reason urdfdom printed, made readable; None if there is none."""
    for line in lines:
        text = line.strip()
        if not text.startswith("Error:"):
            continue
        text = text[len("Error:") :].strip()
        match = _XML_ERROR.fullmatch(text)
        if match:
            name, line_no, element = match.groups()
            text = f"XML error {name} at line {line_no}" + (f" ({element})" if element else "")
        return text
    return None


def quietly(path: Path, build: Callable[[], T]) -> T:
    """``build()`` with urdfdom's stderr lines kept; on failure one RobotLoadError line naming ``path``.

    On success whatever the parser printed (warnings) is passed on to stderr unchanged.
    """
    try:
        with captured_stderr() as lines:
            model = build()
    except Exception as exc:  # pinocchio raises plain RuntimeError/ValueError
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        reason = parser_reason(lines) or first
        raise RobotLoadError(f"cannot read URDF '{path}': {reason}") from None
    if lines:
        print("\n".join(lines), file=sys.stderr)
    return model


def mimic_joints(path: Path) -> dict[str, str]:
    """{mimic joint: the joint it follows} of a URDF file (empty if it has none or is no URDF)."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return {}
    out = {}
    for joint in root.iter("joint"):
        for mimic in joint.findall("mimic"):
            out[str(joint.get("name"))] = str(mimic.get("joint"))
    return out
