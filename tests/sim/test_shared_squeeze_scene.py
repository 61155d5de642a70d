"""The squeeze the Salisbury-style hand is planned with balances the duck it lifts off the shelf.

Seed 4 of shelf / panda_salisbury (configs/bench_scenes.yaml's row) held before the squeeze was
sized for the six gravity directions; sized as the per-actuator largest of six independently
solved load cases, its second finger pushed twice what the weight needs and the duck turned
14.8 deg in the hand during the lift (lift_hold failed). With the squeezing actuators' efforts
solved together across the cases (graspplan.grasps.finger_forces, ``squeezing``), the same grasp
holds. The planner runs to an iteration budget, so the plan does not depend on the machine's speed.
"""

from pathlib import Path

import numpy as np
import pytest

import graspplan
from graspplan.experiment.config import load_config
from graspplan.experiment.outputs import validate_plan
from graspplan.planning.result import PlanStatus
from graspplan.scene import load_scene

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


@pytest.fixture(scope="module")
def shelf_salisbury(tmp_path_factory):
    path = tmp_path_factory.mktemp("shelf_salisbury") / "config.yaml"
    path.write_text(f"extends: {CONFIGS / 'base.yaml'}\nscene: shelf\nrobot: panda_salisbury\n"
                    "planner: {preshape: wide, grasp_rrt: {max_iterations: 400}}\ntime_limit: 600.0\n")
    return load_config(path)


@pytest.mark.slow  # the Salisbury hand's grasp set of the duck (the planner's prior) is built first
def test_the_seed_4_grasp_squeezes_with_balanced_efforts_and_holds_the_duck(shelf_salisbury):
    result = graspplan.plan(shelf_salisbury, seed=4)
    assert result.status is PlanStatus.SOLVED
    assert result.grasp.epsilon == pytest.approx(0.0674, abs=1e-3)  # the grasp of the bench row
    efforts = np.asarray(result.grasp.actuator_efforts)
    # the second finger's proximal flexion (its squeezing actuator) no longer at twice the weight's need
    assert efforts[4] < 0.139 * 0.9
    scene = load_scene(CONFIGS.parent / "envs" / "scenes" / "shelf.yaml", robot="panda_salisbury")
    verdict = validate_plan(scene, result)
    assert verdict.test("lift_hold").held, verdict.reason
    assert verdict.success, verdict.reason
