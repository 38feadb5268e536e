"""Signals in the CLI: SIGTERM/SIGHUP end a command like Ctrl-C; a few steps hold them until done.

``terminating_raises`` turns SIGTERM and SIGHUP into :class:`Terminated` (a
KeyboardInterrupt), so the cleanup written for Ctrl-C (atomic writers removing their
temporary file) runs for them too. ``interrupts_held`` holds SIGINT, SIGTERM and SIGHUP
for a short step that must not be cut in two, e.g. batch writing a plan's file and
recording it in the summary: a signal that arrives meanwhile is delivered right after.
Both act in the main thread only (the only one Python delivers signals to).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

TERMINATING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class Terminated(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM/SIGHUP: cleanup written for Ctrl-C runs for them too."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def terminating_raises() -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only).

    Python's default for them is to die at once, skipping ``finally`` blocks, so the atomic
    writer's temporary file would be left behind. The previous handlers come back after.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_terminated) for s in TERMINATING}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP while the block runs; the first that came is delivered after it.

    Delivered means: the handler that was in place is called (Ctrl-C's raises
    KeyboardInterrupt, ``terminating_raises``'s raises Terminated); a default action is
    taken by re-raising the signal; an ignored signal stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous: dict = {}

    def hold(signum: int, frame: object) -> None:
        held.append(signum)

    try:
        for s in (signal.SIGINT, *TERMINATING):
            previous[s] = signal.signal(s, hold)
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if held:
            handler = previous[held[0]]
            if callable(handler):
                handler(held[0], None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(held[0])
