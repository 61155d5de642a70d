import pytest

from graspplan.robot import load_robot


@pytest.fixture(scope="session")
def panda_gripper():
    return load_robot("panda_gripper")


@pytest.fixture(scope="session")
def panda_barrett():
    return load_robot("panda_barrett")


@pytest.fixture(scope="session")
def panda_allegro():
    return load_robot("panda_allegro")


@pytest.fixture(scope="session")
def panda_salisbury():
    return load_robot("panda_salisbury")


@pytest.fixture(scope="session", params=["panda_gripper", "panda_barrett", "panda_allegro", "panda_salisbury"])
def robot(request):
    return load_robot(request.param)
