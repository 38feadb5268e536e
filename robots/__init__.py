"""Robots for fourier-planner: URDF files, example-robot-data, the paper's two-link arm, planar chains."""

from robots.chain import chain_urdf
from robots.example_robots import example_robot_names, has_floating_base
from robots.loader import load
from robots.model import Robot, plannable_joints
from robots.three_link import three_link_urdf
from robots.two_link import TWO_LINK_NAME, two_link_urdf

__all__ = [
    "TWO_LINK_NAME",
    "Robot",
    "chain_urdf",
    "example_robot_names",
    "has_floating_base",
    "load",
    "plannable_joints",
    "three_link_urdf",
    "two_link_urdf",
]
