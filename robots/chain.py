"""A planar chain of n unit links as a generated URDF: the scaling benchmark of the solvers.

Link i (1..n): 1 kg, 1 m long, centre of mass at its middle, the inertia of a thin
rod about it (m l^2 / 12 about the joint axis, a tenth of that about the others).
Every joint is continuous (no position limit) about z with zero effort and velocity
limits (this library's "no limit"), so gravity along -z produces no joint torque, as
for the two-link arm. The tip frame is ``tip``. ``load("chain-8")`` loads one.
"""

from __future__ import annotations

import re

CHAIN_PATTERN = re.compile(r"chain-([1-9][0-9]*)")


def chain_urdf(n: int) -> str:
    """URDF text of a planar chain of ``n`` >= 1 unit links, joints ``joint1``..``joint<n>``."""
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"a chain needs a whole number of links >= 1, got {n!r}")
    izz = 1.0 / 12.0
    parts = ['<?xml version="1.0"?>', f'<robot name="chain_{n}">', '  <link name="base"/>']
    for i in range(1, n + 1):
        parts.append(
            f"""  <link name="link{i}">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="{izz / 10}" ixy="0" ixz="0" iyy="{izz}" iyz="0" izz="{izz}"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.05 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.0 0.05 0.05"/></geometry>
    </collision>
  </link>
  <joint name="joint{i}" type="continuous">
    <parent link="{"base" if i == 1 else f"link{i - 1}"}"/>
    <child link="link{i}"/>
    <origin xyz="{0.0 if i == 1 else 1.0} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>"""
        )
    parts.append(
        f"""  <link name="tip"/>
  <joint name="tip_joint" type="fixed">
    <parent link="link{n}"/>
    <child link="tip"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""
    )
    return "\n".join(parts)
