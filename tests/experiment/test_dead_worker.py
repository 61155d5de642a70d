"""A bench whose worker process dies mid-task (the OOM killer, a segfault in a C library, kill -9)
stops with :class:`~graspplan.errors.WorkerDied` naming what the worker was doing, instead of
waiting forever for the lost result, and its other workers are stopped.

The job functions are replaced by importable ones of this module, so the spawned workers run them:
one kills its own process with SIGKILL on seed 1, the other sleeps far longer than the test may
take (had the sweep waited for it, or for the lost seed, the deadline would fail the test).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from pathlib import Path

import pytest

from graspplan.errors import WorkerDied
from graspplan.experiment import bench
from graspplan.experiment.config import ExperimentConfig, load_config
from tests.deadline import deadline

HERE = Path(__file__).resolve().parent
BOX_SCENE = HERE / "box_on_table.yaml"
GUARD_S = 180  # spawning two workers and loading a robot on a loaded machine, well within this
ASLEEP_S = 3600


def _kill_me_on_seed_one(seed: int) -> None:
    if seed == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    time.sleep(ASLEEP_S)


def oracle_job_dies_on_seed_one(job: tuple):
    _kill_me_on_seed_one(job[4])


def run_case_dies_on_seed_one(case: bench.BenchCase):
    _kill_me_on_seed_one(case.seed)


def _no_worker_left() -> list:
    deadline_s = time.monotonic() + 30
    while multiprocessing.active_children() and time.monotonic() < deadline_s:
        time.sleep(0.1)
    return multiprocessing.active_children()


def test_a_worker_that_dies_while_the_oracle_checks_a_seed_ends_the_expansion(tmp_path, monkeypatch):
    monkeypatch.setattr(bench, "_oracle_job", oracle_job_dies_on_seed_one)
    config = ExperimentConfig(scene=str(BOX_SCENE), bench={
        "planners": ["grasp_rrt"], "seeds": 1, "workers": 2,
        "scenes": [{"generate": "tabletop", "split": "development", "count": 2, "robot": "panda_gripper"}]})
    with deadline(GUARD_S, "the oracle's pool after a worker died"):
        with pytest.raises(WorkerDied) as raised:
            bench.expand_generated(config, tmp_path / "scenes", workers=2)
    assert raised.value.exitcode == -signal.SIGKILL and raised.value.exit_code == 1
    assert str(raised.value) == (f"a worker process (pid {raised.value.pid}) died (signal 9, SIGKILL) while checking "
                                 "tabletop (development) seed 1 for panda_gripper")
    assert _no_worker_left() == []  # the one asleep on seed 0 was stopped, not waited for


def test_a_worker_that_dies_mid_run_ends_the_sweep(monkeypatch):
    monkeypatch.setattr(bench, "run_case", run_case_dies_on_seed_one)
    config = load_config(HERE / "box_barrett.yaml")
    config = config.model_copy(update={"bench": config.bench.model_copy(
        update={"planners": ["grasp_rrt"], "seeds": [0, 1], "workers": 2})})
    with deadline(GUARD_S, "the sweep's pool after a worker died"):
        with pytest.raises(WorkerDied) as raised:
            bench.run_bench(config)
    assert raised.value.exitcode == -signal.SIGKILL
    assert str(raised.value).endswith(
        "died (signal 9, SIGKILL) while running grasp_rrt on box_on_table.yaml for panda_barrett, seed 1")
    assert _no_worker_left() == []
