"""The suite caches in its own temporary directory, never in ~/.cache/graspplan."""

import os
from pathlib import Path

from graspplan.grasps.cache import resolve_cache_dir
from graspplan.robot.urdf import default_cache_dir


def test_every_cache_of_the_run_is_in_pytest_s_temporary_root(tmp_path_factory):
    basetemp = tmp_path_factory.getbasetemp()
    # the run's root: the basetemp itself, or with xdist the parent of each worker's basetemp
    root = basetemp.parent if os.environ.get("PYTEST_XDIST_WORKER") else basetemp
    assert resolve_cache_dir() == root / "graspplan-cache"  # grasp sets
    assert default_cache_dir() == root / "graspplan-cache" / "urdf"  # URDFs, collision matrices beside them
    assert not resolve_cache_dir().is_relative_to(Path.home() / ".cache")
