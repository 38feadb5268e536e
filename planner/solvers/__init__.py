"""solve() and its back-ends, certification, phase 1, result assembly, mismatch planning (layer 5)."""

from planner.solvers.dispatch import BACKENDS, METHODS, solve

__all__ = ["BACKENDS", "METHODS", "solve"]
