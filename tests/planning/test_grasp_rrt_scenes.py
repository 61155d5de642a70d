"""Grasp-RRT in the confined shipped scenes (shelf compartment, narrow bin) with both hands, and
the free-side approach it needs there."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from graspplan.experiment.config import load_config
from graspplan.experiment.pipeline import prepare, segment_validity
from graspplan.planning.grasp_rrt import GraspRRTParams, open_axis, open_directions, plan_grasp_rrt
from graspplan.planning.result import PlanStatus

BASE_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "base.yaml"
PRESHAPES = {"panda_gripper": "open", "panda_barrett": "spherical"}
DENSE_STEP_RAD = 0.005


def _prepared(scene: str, robot: str):
    config = load_config(BASE_CONFIG)
    config = config.model_copy(update={"planner": config.planner.model_copy(update={"preshape": PRESHAPES[robot]})})
    return prepare(config, robot=robot, scene_file=scene)


def _dense(Q: np.ndarray, step: float) -> np.ndarray:
    """The polyline through the rows of Q (m, n) sampled at most ``step`` apart."""
    out = [Q[:1]]
    for a, b in zip(Q[:-1], Q[1:]):
        k = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
        out.append(a + (np.arange(1, k + 1)[:, None] / k) * (b - a))
    return np.vstack(out)


@pytest.mark.parametrize("scene", ["shelf", "narrow_bin"])
@pytest.mark.parametrize("robot", ["panda_gripper", "panda_barrett"])
def test_grasp_rrt_grasps_in_the_confined_scenes_on_a_densely_collision_free_path(scene, robot):
    prepared = _prepared(scene, robot)
    # ended by an iteration budget, not the clock: seed 0 plans within 150 iterations in each
    params = dataclasses.replace(prepared.config.grasp_rrt_params(), max_iterations=2000)
    result = plan_grasp_rrt(prepared.problem, time_limit=300.0, seed=0, params=params)
    assert result.status is PlanStatus.SOLVED, result.message
    assert [s.name for s in result.segments] == ["transit", "approach", "close", "lift"]
    assert result.grasp.force_closure and result.grasp.epsilon >= params.min_epsilon
    assert result.grasp.n_contacts >= prepared.problem.evaluator.required_contacts
    validity = segment_validity(prepared, result)
    for segment in result.segments:
        Q = segment.waypoints if segment.name == "close" else _dense(segment.waypoints, DENSE_STEP_RAD)
        assert validity[segment.name](Q).all(), segment.name
    # the lift raises the held object by the lift height
    T = prepared.scene.robot.tool_pose
    lift = result.segments[-1].waypoints
    rise = T(lift[-1])[:3, 3] - T(lift[0])[:3, 3]
    np.testing.assert_allclose(rise, [0.0, 0.0, params.lift_height], atol=2e-3)


class _Tube:
    """A target at the origin at the bottom of a vertical tube of radius 0.07 m, open upward:
    clearance of a point = its distance to the tube wall (0 outside or below the floor)."""

    center = np.zeros(3)

    def __init__(self):
        self.queries = 0

    def clearance(self, points):
        self.queries += 1
        points = np.asarray(points)
        radial = 0.07 - np.linalg.norm(points[:, :2], axis=1)
        return np.where(points[:, 2] >= -0.01, np.clip(np.minimum(radial, points[:, 2] + 0.01), 0.0, None), 0.0)


def test_open_directions_of_a_tube_point_up_its_opening_and_are_tested_once_per_target():
    tube = _Tube()
    open_dirs, margins = open_directions(tube, 0.8)
    assert len(open_dirs) > 0 and np.all(margins >= 0)
    # a ray that leaves the tube (0.07 m radius) before 0.25 m has no clearance left
    assert np.all(open_dirs[:, 2] > math.cos(math.atan2(0.07, 0.25)))
    axis = open_axis(open_dirs, margins, np.array([1.0, 0.0, 0.2]))  # a node off to the side
    assert axis @ [0.0, 0.0, 1.0] > math.cos(math.radians(3.0))
    np.testing.assert_allclose(np.linalg.norm(axis), 1.0)
    open_directions(tube, 0.5)
    assert tube.queries == 1


def test_open_directions_need_a_target_with_clearance():
    class Bare:
        center = np.zeros(3)

    assert open_directions(Bare(), 0.8) is None


@pytest.mark.parametrize("field,value", [("p_pregrasp", 1.5), ("p_pregrasp", -0.1), ("pregrasp_distance", 0.0),
                                         ("open_fraction", 0.0), ("open_fraction", 1.2),
                                         ("blocked_penalty", -1.0)])
def test_free_side_params_are_validated(field, value):
    with pytest.raises(ValueError, match=field):
        GraspRRTParams(**{field: value})
