"""Suite-wide setup: the graspplan cache of a test run lives in pytest's temporary directory.

Assembled URDFs, allowed-collision matrices and grasp sets built by the tests go to one directory
per run, ``<basetemp root>/graspplan-cache``, never to ``~/.cache/graspplan``. pytest-xdist gives each
worker a basetemp inside the run's root (``<root>/popen-gwN``), so the workers of one run share the
directory and build each robot's files once between them (the cache writes its files atomically).
Subprocesses started by tests inherit the variable.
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
