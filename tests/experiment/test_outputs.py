"""plan.json round trip and the run files' hygiene."""

import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.experiment.outputs import (
    PLAN_FORMAT,
    PlanFile,
    grasp_contacts,
    load_plan_scene,
    plan_json,
    read_plan,
    write_plan,
)
from graspplan.planning.result import PlanResult
from tests.plan_edits import set_at


def test_plan_json_reads_back_exactly(tmp_path, box_prepared, box_result):
    scene = box_prepared.scene
    plan = PlanFile.of(box_result, scene)
    path = write_plan(plan, tmp_path / "plan.json")
    back = read_plan(path)
    assert load_plan_scene(back).name == scene.name  # the same scene: hashes, joints and limits agree
    assert plan_json(back) == plan_json(plan)
    for name in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(back.result.trajectory, name), getattr(box_result.trajectory, name))
    # plain PlanResult.from_dict reads the file too (the extra keys are ignored)
    data = json.loads(path.read_text())
    assert data["format"] == PLAN_FORMAT
    assert PlanResult.from_dict(data).to_dict() == box_result.to_dict()
    assert not list(tmp_path.glob(".*.tmp"))


def test_malformed_plan_files_name_the_file(tmp_path, box_prepared, box_result):
    scene = box_prepared.scene
    data = PlanFile.of(box_result, scene).to_dict()
    data["trajectory"]["t"] = data["trajectory"]["t"][:-1]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        read_plan(path)
    assert info.value.source == str(path) and "q" in info.value.field
    data = PlanFile.of(box_result, scene).to_dict()
    del data["robot"]
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        read_plan(path)
    assert info.value.source == str(path) and info.value.field == "robot"
    assert info.value.message == "required key is missing"


def test_replay_contacts_are_the_planned_grasp(box_prepared, box_result):
    contacts = grasp_contacts(box_prepared.scene, box_result)
    assert len(contacts) == box_result.grasp.n_contacts
    mesh = box_prepared.scene.target.mesh_world
    distance = np.abs(mesh.nearest.signed_distance(np.array([c.position for c in contacts])))
    assert np.all(distance < 1e-3)  # on the object's surface


def test_the_verdict_squeezes_with_the_plans_finger_force_efforts(monkeypatch, box_prepared, box_result):
    """validate_plan hands the simulated hand the efforts of the plan's finger forces (unloaded
    actuators at their limits); "limits", or a plan without efforts, squeezes at the limits."""
    import dataclasses

    import graspplan.sim
    from graspplan.experiment.outputs import validate_plan
    from graspplan.sim import actuator_effort_limits

    given = []
    monkeypatch.setattr(graspplan.sim, "validate_grasp", lambda scene, trajectory, **kw: given.append(kw))
    scene, limits = box_prepared.scene, actuator_effort_limits(box_prepared.scene.robot)
    planned = np.zeros(limits.size)
    planned[1:] = 0.1 * limits[1:] * np.arange(1, limits.size)
    result = dataclasses.replace(box_result, grasp=dataclasses.replace(box_result.grasp, actuator_efforts=planned))
    validate_plan(scene, result)
    np.testing.assert_allclose(given[-1]["squeeze_effort"], np.r_[limits[0], planned[1:]])
    validate_plan(scene, result, squeeze="limits")
    assert given[-1]["squeeze_effort"] is None
    validate_plan(scene, dataclasses.replace(result, grasp=dataclasses.replace(result.grasp, actuator_efforts=None)))
    assert given[-1]["squeeze_effort"] is None
    with pytest.raises(InputError) as info:
        validate_plan(scene, result, squeeze="full")
    assert info.value.field == "squeeze"


def edited_plan(tmp_path, box_prepared, box_result, edit):
    data = PlanFile.of(box_result, box_prepared.scene).to_dict()
    edit(data)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("keys, value, field, message", [
    (("segments", 0, "waypoints", 1, 2), float("nan"), "segments[0].waypoints[1][2]", "finite number"),
    (("grasp", "q_grasp", 0), float("inf"), "grasp.q_grasp[0]", "finite number"),
    (("grasp", "q_grasp", 1), "0.1", "grasp.q_grasp[1]", "valid number (got '0.1')"),
    (("trajectory", "q", 5, 1), 1e308, "trajectory.q[5][1]", "less than or equal to"),
    (("trajectory", "qd", 2, 0), True, "trajectory.qd[2][0]", "valid number"),
    (("stats", "tree_size"), -1, "stats.tree_size", "greater than or equal to 0"),
    (("scene_sha256",), "abc", "scene_sha256", "should match pattern"),
    (("format",), "graspplan-plan/1", "format", "written by another version of graspplan"),
])
def test_hand_edited_plans_are_refused_when_read(tmp_path, box_prepared, box_result, keys, value, field, message):
    path = edited_plan(tmp_path, box_prepared, box_result, set_at(keys, value))
    with pytest.raises(InputError) as info:
        read_plan(path)
    assert info.value.source == str(path) and info.value.field == field and message in info.value.message


def test_a_non_finite_physics_number_is_refused(tmp_path, box_prepared, box_result):
    verdict = {"success": True, "reason": "held", "slip_m": float("nan")}
    path = edited_plan(tmp_path, box_prepared, box_result, set_at(("physics",), verdict))
    with pytest.raises(InputError) as info:
        read_plan(path)
    assert info.value.field == "physics.slip_m"


def test_joint_values_outside_the_limits_are_refused_against_the_robot(tmp_path, box_prepared, box_result):
    robot = box_prepared.scene.robot
    path = edited_plan(tmp_path, box_prepared, box_result,
                       set_at(("segments", 0, "waypoints", 1, 1), float(robot.upper[1]) + 0.1))
    plan = read_plan(path)  # a finite number of the right type: the file itself is well formed
    with pytest.raises(InputError) as info:
        load_plan_scene(plan)
    assert info.value.field == "segments[0].waypoints[1][1]" and robot.joint_names[1] in info.value.message


def test_a_plan_of_another_or_a_changed_scene_is_refused(tmp_path, box_prepared, box_result):
    scene = box_prepared.scene
    moved = tmp_path / "moved.yaml"
    moved.write_text(scene.path.read_text().replace("pose: {xyz: [0.55, 0.0, -0.02]}", "pose: {xyz: [0.56, 0.0, -0.02]}"))
    assert moved.read_text() != scene.path.read_text()
    for other in (moved, scene.path.parents[2] / "envs" / "scenes" / "tabletop_clutter.yaml"):
        plan = read_plan(edited_plan(tmp_path, box_prepared, box_result, set_at(("scene",), str(other))))
        with pytest.raises(InputError) as info:
            load_plan_scene(plan)
        assert info.value.field == "scene_sha256" and "is not the one this plan was made in" in info.value.message
    plan = read_plan(edited_plan(tmp_path, box_prepared, box_result, set_at(("robot_sha256",), "0" * 64)))
    with pytest.raises(InputError, match="is not the one this plan was made with") as info:
        load_plan_scene(plan)
    assert info.value.field == "robot_sha256"


def test_a_reformatted_scene_file_keeps_its_hash(tmp_path, box_prepared, box_result):
    from graspplan.scene import load_scene
    from graspplan.scene.digest import scene_digest

    scene = box_prepared.scene
    copy = tmp_path / "copy.yaml"
    copy.write_text("# the same scene, another comment\n" + scene.path.read_text().replace("0.50", "0.5"))
    assert scene_digest(load_scene(copy, robot=scene.robot.name)) == scene_digest(scene)
