"""Inverse dynamics on samples, kinematics and IK, simplified models, forward simulation (layer 3)."""
