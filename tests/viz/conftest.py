"""Fixtures of the replay tests: one headless Chromium per session and the demo scene."""

from __future__ import annotations

import shutil

import pytest

from .harness import INSTALL_HINT, HeadlessChromium, make_demo_scene, processes_in_session


@pytest.fixture(scope="session")
def chromium():
    """A headless Chromium for the whole session; fails (never skips) when chromium is missing."""
    executable = shutil.which("chromium")
    if executable is None:
        pytest.fail(INSTALL_HINT, pytrace=False)
    browser = HeadlessChromium(executable)
    try:
        yield browser
    finally:
        browser.close()
    assert processes_in_session(browser.proc.pid) == [], "chromium left processes behind"


@pytest.fixture
def demo_scene():
    return make_demo_scene()
