"""The plan pipeline on a real robot: the box on the table with the three-finger hand."""

import json

import numpy as np
import pytest

import graspplan
from graspplan.errors import ConfigError, InputError
from graspplan.experiment.pipeline import prepare, run_planner
from graspplan.timing import limit_ratios

from .conftest import HERE


def without_wall_clock(result) -> dict:
    data = result.to_dict()
    data["stats"].pop("planning_time_s")
    return data


def test_the_plan_is_timed_within_the_limits_and_collision_free(box_prepared, box_result):
    result, scene, limits = box_result, box_prepared.scene, box_prepared.limits
    assert result.solved, result.message
    trajectory = result.trajectory
    assert [s.label for s in trajectory.segments] == [s.name for s in result.segments] == \
        ["transit", "approach", "close", "lift"]
    ratios = limit_ratios(trajectory, limits.velocity, limits.acceleration)
    assert ratios.velocity <= 1 + 1e-9 and ratios.acceleration <= 1 + 1e-9
    np.testing.assert_allclose(np.diff(trajectory.t), 1 / box_prepared.config.timing.control_rate_hz, rtol=1e-6)
    # Starts at the scene's start with the pre-shape, closes on the grasp, ends lifted.
    x_start = box_prepared.problem.x_start
    np.testing.assert_allclose(trajectory.q[0], box_prepared.problem.model.full_q(x_start), atol=1e-9)
    close = trajectory.segment("close")
    np.testing.assert_allclose(trajectory.q[close.end], result.grasp.q_closed, atol=1e-9)
    z_closed = scene.robot.tool_pose(trajectory.q[close.end], frame="tcp")[2, 3]
    z_end = scene.robot.tool_pose(trajectory.q[-1], frame="tcp")[2, 3]
    assert z_end - z_closed == pytest.approx(box_prepared.config.lift_height, abs=2e-3)
    # Independent re-check with the scene's own collision world: nothing touched before closing.
    approach = trajectory.segment("approach")
    assert not any(scene.collision.in_collision(q) for q in trajectory.q[: approach.end + 1])
    assert result.grasp.force_closure and result.grasp.n_contacts >= 3


def test_same_config_and_seed_give_the_same_plan(box_config, box_prepared, box_result):
    again = graspplan.plan(box_config)  # the public API, a fresh problem
    assert json.dumps(without_wall_clock(again)) == json.dumps(without_wall_clock(box_result))
    np.testing.assert_array_equal(again.trajectory.q, box_result.trajectory.q)


@pytest.mark.parametrize("kwargs, field, expected", [
    ({"planner": "rrt_star"}, "planner", "grasp_rrt, ranked_rrtconnect"),
    ({"time_limit": 0.0}, "time_limit", "> 0"),
    ({"time_limit": float("nan")}, "time_limit", "> 0"),
    ({"seed": -1}, "seed", ">= 0"),
])
def test_bad_query_arguments(box_prepared, kwargs, field, expected):
    with pytest.raises(InputError) as info:
        run_planner(box_prepared, **kwargs)
    assert info.value.field == field and expected in info.value.message


def test_unknown_preshape_names_the_config_key(box_config, box_prepared):
    config = box_config.model_copy(update={"planner": box_config.planner.model_copy(update={"preshape": "fist"})})
    with pytest.raises(ConfigError) as info:
        prepare(config, box_prepared.scene)
    assert info.value.field == "planner.preshape" and "spherical" in info.value.message


def scene_file(tmp_path, obstacle_xyz=None, target_xyz=(0.5, 0.0, 0.05)):
    text = (HERE / "box_on_table.yaml").read_text().replace("pose: {xyz: [0.5, 0.0, 0.05]}",
                                                           f"pose: {{xyz: {list(target_xyz)}}}")
    if obstacle_xyz is not None:
        text += (f"  - name: post\n    primitive: {{type: box, extents: [0.1, 0.1, 0.1]}}\n"
                 f"    pose: {{xyz: {list(obstacle_xyz)}}}\n")
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def test_start_in_collision_is_bad_input(tmp_path, box_config, box_prepared):
    robot = box_prepared.scene.robot
    p_tcp = robot.tool_pose(box_prepared.problem.model.full_q(box_prepared.problem.x_start), frame="tcp")[:3, 3]
    path = scene_file(tmp_path, obstacle_xyz=p_tcp.tolist())
    with pytest.raises(InputError) as info:
        prepare(box_config, scene_file=str(path))
    assert info.value.field == "q_start" and "in collision" in info.value.message and "post" in info.value.message
    assert info.value.source == str(path)


def test_object_out_of_reach_is_bad_input(tmp_path, box_config):
    path = scene_file(tmp_path, target_xyz=(0.5, 1.6, 0.05))
    with pytest.raises(InputError) as info:
        prepare(box_config, scene_file=str(path))
    assert info.value.field == "target.pose" and "out of reach" in info.value.message
