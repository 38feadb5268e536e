"""Pictures of plans: overlays, the meshcat scene, offline HTML, live replay, figures.

matplotlib and meshcat are imported only inside the functions that draw, so importing
this package stays cheap. The public drawing functions are re-exported lazily:
``planner.viz.write_html(result, path)`` and ``planner.viz.replay(result)``.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "write_html": "planner.viz.html",
    "html_document": "planner.viz.html",
    "check_html_path": "planner.viz.html",
    "replay": "planner.viz.live",
    "check_replay_options": "planner.viz.live",
    "figure": "planner.viz.plot",
    "save_figure": "planner.viz.plot",
    "plot_files": "planner.viz.plot",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    """Import the module of a public name on first use (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'planner.viz' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
