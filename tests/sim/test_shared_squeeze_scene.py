"""The squeeze the Salisbury-style hand is planned with holds the duck it lifts off the shelf.

Seed 4 of shelf / panda_salisbury (configs/bench_scenes.yaml's row) held before the squeeze was
sized for the six gravity directions; sized as the per-actuator largest of six independently
solved load cases, its second finger pushed twice what the weight needs and the duck turned
14.8 deg in the hand during the lift (lift_hold failed). With the squeezing actuators' efforts
solved together across the cases (graspplan.grasps.finger_forces, ``squeezing``), that grasp held.
Synthesis has changed since (the support plane, contact normals on edges), so seed 4 now closes on
another grasp; what stays is that the plan's own efforts, as the verdict applies them, hold it. The
planner runs to an iteration budget, so the plan does not depend on the machine's speed.
"""
from pathlib import Path

import numpy as np
import pytest

import graspplan
from graspplan.experiment.config import load_config
from graspplan.experiment.outputs import validate_plan
from graspplan.planning.result import PlanStatus
from graspplan.scene import load_scene
from graspplan.sim import actuator_effort_limits

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def shelf_salisbury(tmp_path_factory):
    path = tmp_path_factory.mktemp("shelf_salisbury") / "config.yaml"
    path.write_text(f"extends: {CONFIGS / 'base.yaml'}\nscene: shelf\nrobot: panda_salisbury\n"
                    "planner: {preshape: wide, grasp_rrt: {max_iterations: 400}}\ntime_limit: 600.0\n")
    return load_config(path)


@pytest.mark.slow  # the Salisbury hand's grasp set of the duck (the planner's prior) is built first
def test_the_seed_4_plan_holds_the_duck_with_its_planned_efforts(shelf_salisbury):
    result = graspplan.plan(shelf_salisbury, seed=4)
    assert result.status is PlanStatus.SOLVED
    scene = load_scene(CONFIGS.parent / "envs" / "scenes" / "shelf.yaml", robot="panda_salisbury")
    efforts = np.asarray(result.grasp.actuator_efforts)
    assert np.any(efforts > 0.0) and np.all(efforts <= actuator_effort_limits(scene.robot) + 1e-9)
    verdict = validate_plan(scene, result)
    assert verdict.test("lift_hold").held, verdict.reason
    assert verdict.success, verdict.reason
