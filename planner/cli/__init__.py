"""``fourier-plan``: the command-line interface (entry point ``planner.cli:main``)."""

from planner.cli.app import main

__all__ = ["main"]
