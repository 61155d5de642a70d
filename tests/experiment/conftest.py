from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
BOX_CONFIG = HERE / "box_barrett.yaml"


@pytest.fixture(scope="session")
def box_config():
    from graspplan.experiment.config import load_config

    return load_config(BOX_CONFIG)


@pytest.fixture(scope="session")
def box_prepared(box_config):
    from graspplan.experiment.pipeline import prepare

    return prepare(box_config)


@pytest.fixture(scope="session")
def box_result(box_prepared):
    from graspplan.experiment.pipeline import run_planner

    return run_planner(box_prepared)
