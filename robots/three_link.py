"""A three-link arm in a vertical plane (joints about y, gravity along -z)."""

from __future__ import annotations

THREE_LINK_NAME = "three-link-vertical"


def three_link_urdf(
    masses_kg: tuple[float, float, float] = (1.0, 1.0, 1.0),
    lengths_m: tuple[float, float, float] = (0.5, 0.5, 0.5),
    inertias_kgm2: tuple[float, float, float] = (0.02, 0.02, 0.02),
) -> str:
    """URDF text of a planar three-link arm moving in the x-z plane, under gravity.

    Each link's centre of mass is at its middle; joints are continuous with zero
    (meaning no) effort and velocity limits.
    """
    links, joints = [], []
    parent, offset = "base", 0.0
    for i in range(3):
        m, length, inertia = masses_kg[i], lengths_m[i], inertias_kgm2[i]
        links.append(
            f"""  <link name="link{i + 1}">
    <inertial>
      <origin xyz="{length / 2} 0 0" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
    <visual>
      <origin xyz="{length / 2} 0 0" rpy="0 0 0"/>
      <geometry><box size="{length} 0.05 0.05"/></geometry>
    </visual>
  </link>"""
        )
        joints.append(
            f"""  <joint name="joint{i + 1}" type="continuous">
    <parent link="{parent}"/>
    <child link="link{i + 1}"/>
    <origin xyz="{offset} 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="0"/>
  </joint>"""
        )
        parent, offset = f"link{i + 1}", length
    body = "\n".join(links + joints)
    return f"""<?xml version="1.0"?>
<robot name="three_link_vertical">
  <link name="base"/>
{body}
</robot>
"""
