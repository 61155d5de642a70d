from pathlib import Path

import pytest

import graspplan
from graspplan.errors import InputError
from graspplan.planning import GraspRRTParams, PlanStatus, plan
from graspplan.planning.baseline import BaselineParams

SCENE = Path(__file__).resolve().parents[2] / "envs" / "scenes" / "tabletop_clutter.yaml"


@pytest.fixture(scope="module")
def scene():
    return graspplan.load_scene(SCENE, robot="panda_gripper")


def test_plan_grasps_the_mug_with_the_gripper_and_is_deterministic(scene):
    a = plan(scene, "grasp_rrt", seed=3, time_limit=20.0)
    b = plan(scene, "grasp_rrt", seed=3, time_limit=20.0)
    assert a.status is PlanStatus.SOLVED, a.message
    assert a.grasp.force_closure and a.grasp.n_contacts >= 2
    assert a.to_dict() | {"stats": None} == b.to_dict() | {"stats": None}  # all but the timings
    assert a.joint_names == scene.robot.joint_names


def test_unknown_planner_lists_the_planners(scene):
    with pytest.raises(InputError, match="unknown planner 'rrt_star'; available: grasp_rrt, ranked_rrtconnect"):
        plan(scene, "rrt_star")


def test_parameters_of_the_other_planner_are_refused(scene):
    with pytest.raises(InputError, match="takes GraspRRTParams, got BaselineParams"):
        plan(scene, "grasp_rrt", params=BaselineParams())


@pytest.mark.parametrize("time_limit", [0.0, -1.0])
def test_time_limit_not_positive_is_invalid_input(scene, time_limit):
    result = plan(scene, "grasp_rrt", time_limit=time_limit, params=GraspRRTParams())
    assert result.status is PlanStatus.INVALID_INPUT and result.segments == ()


def test_unknown_preshape_is_refused(scene):
    with pytest.raises(InputError, match="unknown pre-shape 'fist'; available: open, wide, pinch"):
        plan(scene, "grasp_rrt", preshape="fist")
