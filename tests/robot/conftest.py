import pytest

from graspplan.robot import load_robot


@pytest.fixture(scope="session")
def panda_gripper():
    return load_robot("panda_gripper")


@pytest.fixture(scope="session")
def panda_barrett():
    return load_robot("panda_barrett")


@pytest.fixture(scope="session", params=["panda_gripper", "panda_barrett", "panda_allegro"])
def robot(request):
    return load_robot(request.param)
