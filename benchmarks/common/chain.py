"""Planar N-link chains for the scaling benchmark: generated URDF files.

Unit links (1 m, 1 kg, centre of mass at the middle, a thin rod's inertia
m L^2 / 12 about the z axis through it), revolute joints about z, no limits (URDF
effort and velocity 0 mean "none" to the planner). Gravity along -z gives no joint
torque, as for the paper's two-link arm.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

ROD_IZZ = 1.0 / 12.0  # kg m^2, 1 kg rod of 1 m about its centre
THIN = 1e-4  # kg m^2, about the rod's own axis and the third axis (kept > 0)


def chain_urdf(n: int) -> str:
    """URDF text of a planar chain of ``n`` unit links and revolute-z joints, no limits."""
    if n < 1:
        raise ValueError(f"a chain needs at least one link, got {n}")
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '  <link name="base"/>']
    for i in range(1, n + 1):
        parts.append(
            f'  <link name="link{i}"><inertial><origin xyz="0.5 0 0" rpy="0 0 0"/><mass value="1"/>'
            f'<inertia ixx="{THIN}" ixy="0" ixz="0" iyy="{ROD_IZZ}" iyz="0" izz="{ROD_IZZ}"/>'
            "</inertial></link>"
        )
        parent = "base" if i == 1 else f"link{i - 1}"
        offset = "0 0 0" if i == 1 else "1 0 0"
        parts.append(
            f'  <joint name="joint{i}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="{offset}" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            '<limit lower="0" upper="0" effort="0" velocity="0"/></joint>'
        )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def chain_path(n: int, folder: str | Path | None = None) -> Path:
    """Write :func:`chain_urdf` to ``folder`` (default: a temporary folder) and return the path."""
    folder = Path(folder) if folder is not None else Path(tempfile.gettempdir()) / "fourier-planner-chains"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"chain{n}.urdf"
    text = chain_urdf(n)
    if not path.exists() or path.read_text() != text:
        tmp = path.with_suffix(".tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path
