from functools import lru_cache
from pathlib import Path

import pytest

import graspplan

SCENES_DIR = Path(__file__).resolve().parents[2] / "envs" / "scenes"
SCENE_NAMES = ("tabletop_clutter", "shelf", "narrow_bin")
ROBOT_NAMES = ("panda_gripper", "panda_barrett")


@lru_cache(maxsize=None)
def _cached_scene(scene: str, robot: str):
    return graspplan.load_scene(SCENES_DIR / f"{scene}.yaml", robot=robot)


@pytest.fixture(scope="session")
def shipped_scene():
    """load(scene_name, robot_name) -> Scene, each loaded once per session. Tests that change a
    world's state (attach, closing) restore it."""
    return _cached_scene


@pytest.fixture(scope="session")
def scenes_dir():
    return SCENES_DIR


@pytest.fixture(params=SCENE_NAMES)
def scene_name(request):
    return request.param


@pytest.fixture(params=ROBOT_NAMES)
def robot_name(request):
    return request.param


@pytest.fixture
def tabletop(shipped_scene):
    return shipped_scene("tabletop_clutter", "panda_gripper")
