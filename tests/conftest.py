"""Suite-wide setup: the graspplan cache of a test run lives in pytest's temporary directory.

Assembled URDFs, allowed-collision matrices and grasp sets built by the tests go to one directory
per run, ``<basetemp root>/graspplan-cache``, never to ``~/.cache/graspplan``. pytest-xdist gives each
worker a basetemp inside the run's root (``<root>/popen-gwN``), so the workers of one run share the
directory and build each robot's files once between them (the cache writes its files atomically).
Subprocesses started by tests inherit the variable.

A signal a test sends its own process stays recorded after the test's ``signals.handled()`` block
(:func:`graspplan.signals.received`, as the CLI reads it), and the planners stop on a recorded
signal; each test therefore ends by forgetting it, so that a later test in the same process (an
xdist worker's) is not interrupted by it.
"""

from __future__ import annotations

import os

import pytest

from graspplan.grasps.cache import CACHE_ENV


@pytest.fixture(scope="session", autouse=True)
def graspplan_cache(tmp_path_factory):
    """The run's cache directory, exported as ``$GRASPPLAN_CACHE`` for the whole session."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    cache = root / "graspplan-cache"
    cache.mkdir(exist_ok=True)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENV, str(cache))
        yield cache


@pytest.fixture(autouse=True)
def forget_recorded_signals():
    """After each test: no signal recorded (entering ``signals.handled()`` anew clears it)."""
    yield
    from graspplan import signals

    with signals.handled():
        pass
