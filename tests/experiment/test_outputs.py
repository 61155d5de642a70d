"""plan.json round trip and the run files' hygiene."""

import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.experiment.outputs import (
    PLAN_FORMAT,
    PlanFile,
    grasp_contacts,
    plan_json,
    read_plan,
    remove_outputs,
    write_plan,
)
from graspplan.planning.result import PlanResult


def test_plan_json_reads_back_exactly(tmp_path, box_prepared, box_result):
    scene = box_prepared.scene
    plan = PlanFile(box_result, scene.path, scene.robot.name, None, None)
    path = write_plan(plan, tmp_path / "plan.json")
    back = read_plan(path)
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
    data = PlanFile(box_result, scene.path, scene.robot.name, None, None).to_dict()
    data["trajectory"]["t"] = data["trajectory"]["t"][:-1]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        read_plan(path)
    assert info.value.source == str(path) and "q" in info.value.field
    data = PlanFile(box_result, scene.path, scene.robot.name, None, None).to_dict()
    del data["robot"]
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="malformed plan"):
        read_plan(path)


def test_remove_outputs_deletes_only_run_files(tmp_path):
    for name in ("plan.json", "trajectory.csv", "replay.html", "notes.txt"):
        (tmp_path / name).write_text("x")
    remove_outputs(tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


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
