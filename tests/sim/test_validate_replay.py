"""The verdict's replay is one step function (:class:`graspplan.sim.drive.ScheduleDriver`) that
the benchmarks call too.

``verdicts_box_plans.json`` holds the verdicts (pybullet and MuJoCo, two trials) that main's
verdict gave, at commit cda6aa5, before its replay loop was moved into the driver, on the tests'
box plans: the gripper's side grasp (also on a frictionless box, which slips out) and the
three-finger hand's top grasp. The verdict must still give exactly these: moving the loop changes
nothing of what is commanded. (A change to the hands' actuation or to an engine world changes
them for a reason: such a change reruns the capture and says so.)
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan.sim import PhysicsVerdict, ValidationParams, validate_grasp
from graspplan.sim.bullet_world import BulletWorld
from graspplan.sim.validate import replay_schedule

from .conftest import R_TOP, grasp_trajectory, side_grasp_trajectory

PINNED = json.loads(Path(__file__).with_name("verdicts_box_plans.json").read_text())
EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _plan(name: str, box_scene, box_scene_barrett):
    if name.startswith("panda_barrett/top"):
        T_world_grasp = np.eye(4)
        T_world_grasp[:3, :3] = R_TOP
        T_world_grasp[:3, 3] = [0.5, 0.0, 0.10]
        return box_scene_barrett, grasp_trajectory(box_scene_barrett, T_world_grasp)
    scene = box_scene
    if "frictionless" in name:
        scene = dataclasses.replace(scene, target=dataclasses.replace(scene.target, friction=0.0))
    return scene, side_grasp_trajectory(box_scene)


@pytest.mark.parametrize("name", sorted(PINNED))
def test_the_verdict_is_the_one_main_gave_before_the_replay_step_moved(name, box_scene, box_scene_barrett):
    scene, trajectory = _plan(name, box_scene, box_scene_barrett)
    engine = name.rsplit("/", 1)[-1]
    verdict = validate_grasp(scene, trajectory, params=ValidationParams(engine=engine), trials=2)
    assert verdict == PhysicsVerdict.from_dict(PINNED[name])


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
