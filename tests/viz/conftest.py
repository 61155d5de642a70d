"""Fixtures of the replay tests: one headless Chromium per session and the demo scene.

Without a ``chromium`` on the PATH the render tests are skipped, saying how to install it; with
``GRASPPLAN_REQUIRE_CHROMIUM=1`` in the environment (``.ci/run`` sets it) they fail instead, so CI
never skips them silently.
"""

from __future__ import annotations

import os
import shutil

import pytest

from .harness import INSTALL_HINT, REQUIRE_ENV, HeadlessChromium, make_demo_scene, processes_in_session


@pytest.fixture(scope="session")
def chromium():
    """A headless Chromium for the whole session; a missing chromium skips (or fails, see above)."""
    executable = shutil.which("chromium")
    if executable is None:
        if os.environ.get(REQUIRE_ENV) == "1":
            pytest.fail(f"{REQUIRE_ENV}=1 but no chromium on the PATH; {INSTALL_HINT}", pytrace=False)
        pytest.skip(INSTALL_HINT)
    browser = HeadlessChromium(executable)
    try:
        yield browser
    finally:
        browser.close()
    assert processes_in_session(browser.proc.pid) == [], "chromium left processes behind"


@pytest.fixture
def demo_scene():
    return make_demo_scene()
