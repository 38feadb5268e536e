"""Suite-wide options: ``--no-browser`` (or NO_BROWSER=1) skips the tests that need Chromium."""

from __future__ import annotations

import os
import signal

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--no-browser",
        action="store_true",
        default=os.environ.get("NO_BROWSER") == "1",
        help="skip the browser (Chromium) tests instead of failing them when no browser is found",
    )


@pytest.fixture(autouse=True, scope="session")
def _ctrl_c_reaches_the_tests():
    """Deliver SIGINT as KeyboardInterrupt, even to a run started with it ignored.

    A runner started in the background without job control (``cmd &`` in a script, nohup)
    inherits SIGINT ignored, and so would every process it starts: the Ctrl-C tests (batch,
    replay) would see no Ctrl-C at all. A handler, unlike "ignored", is not inherited by the
    processes the tests start, so they get Python's default Ctrl-C as well.
    """
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        yield
        return
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
