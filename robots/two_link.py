"""The paper's two-link planar arm (Figure 1) as a generated URDF.

M1 = M2 = 1 kg, I1 = I2 = 0.1 kg m^2 about each centre of mass, link lengths
D1 = D2 = 1 m, centres of mass at d1 = d2 = 0.5 m from their joints. Both joints
turn about z, so gravity along -z produces no joint torque, as in the paper.
"""

from __future__ import annotations

TWO_LINK_NAME = "two-link"


def two_link_urdf(
    masses_kg: tuple[float, float] = (1.0, 1.0),
    inertias_kgm2: tuple[float, float] = (0.1, 0.1),
    lengths_m: tuple[float, float] = (1.0, 1.0),
    com_m: tuple[float, float] = (0.5, 0.5),
) -> str:
    """URDF text of a planar two-link arm; defaults are the paper's Figure 1 values.

    The joints are continuous (no position limit, as in the paper) with zero effort
    and velocity limits, which by this library's convention mean "no limit".
    """
    links = []
    for i in range(2):
        m, inertia, length, com = masses_kg[i], inertias_kgm2[i], lengths_m[i], com_m[i]
        colour = ("0.2 0.4 0.8 1", "0.9 0.5 0.1 1")[i]
        links.append(
            f"""  <link name="link{i + 1}">
    <inertial>
      <origin xyz="{com} 0 0" rpy="0 0 0"/>
      <mass value="{m}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
    <visual>
      <origin xyz="{length / 2} 0 0" rpy="0 0 0"/>
      <geometry><box size="{length} 0.06 0.06"/></geometry>
      <material name="link{i + 1}_colour"><color rgba="{colour}"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
      <material name="joint{i + 1}_colour"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="{length / 2} 0 0" rpy="0 0 0"/>
      <geometry><box size="{length} 0.06 0.06"/></geometry>
    </collision>
  </link>"""
        )
    d1 = lengths_m[0]
    return f"""<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
{links[0]}
{links[1]}
  <link name="tip"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="{d1} 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0" velocity="0"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="{lengths_m[1]} 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""
