"""The verdict's replay is one step function (:class:`graspplan.sim.drive.ScheduleDriver`) that
the benchmarks call too, so a benchmark replays a plan exactly as the verdict does."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan.sim import ValidationParams, validate_grasp
from graspplan.sim.bullet_world import BulletWorld
from graspplan.sim.validate import replay_schedule

from .conftest import side_grasp_trajectory

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _bench_mujoco():
    spec = importlib.util.spec_from_file_location("bench_mujoco", EXPERIMENTS / "bench_mujoco.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_mujoco"] = module
    spec.loader.exec_module(module)
    return module


def test_the_mujoco_benchmark_commands_what_the_verdict_commands(box_scene, side_grasp_box, monkeypatch):
    commanded: list[list[np.ndarray]] = []
    command = BulletWorld.command

    def recording(self, *targets):
        commanded[-1].append(np.concatenate([np.asarray(t, dtype=float) for t in targets]))
        command(self, *targets)

    monkeypatch.setattr(BulletWorld, "command", recording)
    params = ValidationParams()
    commanded.append([])
    validate_grasp(box_scene, side_grasp_box, params=params)
    commanded.append([])
    _bench_mujoco().replay("pybullet", box_scene, side_grasp_box, params)
    verdict_run, bench_run = commanded
    schedule = replay_schedule(box_scene.robot, side_grasp_box, params)
    # the first command is reset's; then one per schedule step, the same in both, to the end of the
    # lift (the verdict then runs its hold tests, the benchmark its hold on the last commands)
    assert len(bench_run) == 1 + schedule.n_steps and len(verdict_run) > len(bench_run)
    np.testing.assert_array_equal(np.array(bench_run), np.array(verdict_run[: len(bench_run)]))


@pytest.fixture(scope="module")
def side_grasp_box(box_scene):
    return side_grasp_trajectory(box_scene)
