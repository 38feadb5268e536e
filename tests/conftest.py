"""Suite-wide options: ``--no-browser`` (or NO_BROWSER=1) skips the tests that need Chromium."""

from __future__ import annotations

import os

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--no-browser",
        action="store_true",
        default=os.environ.get("NO_BROWSER") == "1",
        help="skip the browser (Chromium) tests instead of failing them when no browser is found",
    )
