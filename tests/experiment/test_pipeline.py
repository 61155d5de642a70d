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


def test_plan_takes_a_loaded_scene_and_plans_as_from_its_file(box_result):
    scene = graspplan.load_scene(HERE / "box_on_table.yaml")
    # default experiment settings; the first grasp ends the search long before the time limit
    from_scene = graspplan.plan(scene, seed=1, time_limit=300.0)
    from_file = graspplan.plan(HERE / "box_on_table.yaml", seed=1, time_limit=300.0)
    assert from_scene.solved, from_scene.message
    assert json.dumps(without_wall_clock(from_scene)) == json.dumps(without_wall_clock(from_file))


# -- the timed transit re-checked: tighter corners, or path_invalid -----------------------------------

def distance_to_polyline(Q: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Joint-space distance of each row of Q (m, n) from the polyline through the rows of P (k, n)."""
    d = np.full(len(Q), np.inf)
    for a, b in zip(P[:-1], P[1:]):
        t = np.clip(((Q - a) @ (b - a)) / ((b - a) @ (b - a)), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(Q - (a + t[:, None] * (b - a)), axis=1))
    return d


@pytest.fixture(scope="module")
def cornered(box_config):
    """The box plan, timed with corners rounded within 0.2 rad, its transit replaced by one with a
    sharp corner (joint 1 swung 0.5 rad out at the middle)."""
    import dataclasses

    from graspplan.planning.result import PathSegment

    config = box_config.model_copy(update={"timing": box_config.timing.model_copy(update={"max_deviation": 0.2})})
    prepared = prepare(config)
    result = run_planner(prepared)
    start, end = result.segments[0].waypoints[[0, -1]]
    corner = 0.5 * (start + end)
    corner[prepared.scene.robot.arm_indices[0]] += 0.5
    transit = PathSegment("transit", np.array([start, corner, end]))
    return prepared, dataclasses.replace(result, segments=(transit, *result.segments[1:]), trajectory=None)


def corridor_validity(monkeypatch, prepared, waypoints: np.ndarray, width: float) -> None:
    """Make the transit's collision test 'within ``width`` rad of its waypoints' polyline'."""
    from graspplan.experiment import pipeline

    real = pipeline.segment_validity

    def validity(prepared_, result_):
        tests = real(prepared_, result_)
        tests["transit"] = lambda Q: distance_to_polyline(Q, waypoints) <= width
        return tests

    monkeypatch.setattr(pipeline, "segment_validity", validity)


def test_a_timed_transit_leaving_the_free_corridor_is_retimed_with_tighter_corners(cornered, monkeypatch, caplog):
    from graspplan.experiment.pipeline import _timed

    prepared, result = cornered
    waypoints = result.segments[0].waypoints
    corridor_validity(monkeypatch, prepared, waypoints, width=0.04)
    with caplog.at_level("INFO", logger="graspplan.experiment.pipeline"):
        timed = _timed(prepared, result)
    assert timed.solved and "tightening the corner rounding" in caplog.text
    transit = timed.trajectory.segment("transit")
    # rounded within 0.2 rad the corner left the 4 cm corridor; within 0.02 rad it stays inside
    deviation = distance_to_polyline(timed.trajectory.q[transit.start:transit.end + 1], waypoints)
    assert 0.0 < deviation.max() <= 0.02 + 1e-6


def test_a_timed_transit_that_still_collides_is_path_invalid(cornered, monkeypatch):
    from graspplan.experiment.pipeline import _timed
    from graspplan.planning.result import PlanStatus

    prepared, result = cornered
    corridor_validity(monkeypatch, prepared, result.segments[0].waypoints, width=0.005)  # tighter than 0.02
    invalid = _timed(prepared, result)
    assert invalid.status is PlanStatus.PATH_INVALID and invalid.trajectory is None
    assert invalid.message.startswith("the timed trajectory collides in its transit segment at t = ")
    assert invalid.stats == result.stats and invalid.seed == result.seed


def test_a_planned_tabletop_grasp_with_the_gripper_holds_in_physics():
    """The mug grasped with the parallel-jaw gripper (seed 2: a centred grasp, epsilon 0.077)."""
    from graspplan.experiment.config import load_config
    from graspplan.sim import validate_grasp

    config = load_config(HERE.parents[1] / "configs" / "tabletop_gripper.yaml")
    planner = config.planner.model_copy(update={"grasp_rrt": config.planner.grasp_rrt.model_copy(
        update={"max_iterations": 2000})})
    prepared = prepare(config.model_copy(update={"planner": planner, "time_limit": 300.0}))
    result = run_planner(prepared, seed=2)
    assert result.solved, result.message
    verdict = validate_grasp(prepared.scene, result.trajectory)
    assert verdict.success and verdict.reason == "held"
    lift = prepared.config.lift_height
    # the mug rose with the palm by the lift height, did not slide in the jaws, both jaws still on it,
    # and the approach did not push it before the jaws closed
    assert verdict.palm_lift_m == pytest.approx(lift, abs=2e-3)
    assert verdict.lift_height_m == pytest.approx(verdict.palm_lift_m, abs=2e-3)
    assert verdict.test("lift_hold").worst_slip_m < 2e-3
    assert verdict.n_touching_links == 2
    assert verdict.push_m < 1e-3
