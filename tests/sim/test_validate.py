"""Physics validation: real pybullet grasps of a box that hold, slip out, or never happen."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.sim import PhysicsVerdict, ValidationParams, WorldParams, validate_grasp
from graspplan.sim.validate import build_schedule, closing_targets
from graspplan.timing import Segment, Trajectory

from .conftest import LIFT_M, R_TOP, grasp_trajectory, side_grasp_trajectory


@pytest.fixture(scope="module")
def side_grasp(box_scene):
    return side_grasp_trajectory(box_scene)


@pytest.fixture(scope="module")
def held(box_scene, side_grasp):
    return validate_grasp(box_scene, side_grasp)


def with_target(scene, **changes):
    return dataclasses.replace(scene, target=dataclasses.replace(scene.target, **changes))


def test_side_grasp_of_a_box_holds_through_lift_and_hold(held):
    assert held.success, held.reason
    assert held.reason == "held"
    assert held.slip_m < 0.01
    assert held.lift_height_m == pytest.approx(LIFT_M, abs=0.01)
    assert held.palm_lift_m == pytest.approx(LIFT_M, abs=0.005)
    assert held.n_touching_links == 2  # both jaws
    assert held.n_contacts >= 2
    assert held.disturbance_m < 0.005  # the approach did not push the box


def test_three_finger_hand_holds_the_box_from_above(box_scene_barrett):
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = R_TOP  # finger 3 opposes fingers 1 and 2 across the box (along x)
    T_world_grasp[:3, 3] = [0.5, 0.0, 0.10]  # 2 cm below the top face
    verdict = validate_grasp(box_scene_barrett, grasp_trajectory(box_scene_barrett, T_world_grasp))
    assert verdict.success, verdict.reason
    assert verdict.slip_m < 0.01
    assert verdict.lift_height_m == pytest.approx(LIFT_M, abs=0.01)
    assert verdict.n_touching_links >= 3


def test_same_inputs_give_the_same_verdict(box_scene, side_grasp, held):
    assert validate_grasp(box_scene, side_grasp) == held


def test_frictionless_box_slips_out_of_the_jaws(box_scene, side_grasp):
    verdict = validate_grasp(with_target(box_scene, friction=0.0), side_grasp)
    assert not verdict.success
    assert verdict.reason.startswith("object not lifted")
    assert verdict.lift_height_m < 0.01


@pytest.mark.parametrize("factor, holds", [(2.0, True), (0.5, False)])
def test_grip_force_needed_matches_coulomb_friction(box_scene, side_grasp, factor, holds):
    # Two jaws squeezing with force F hold a weight m g by friction iff 2 mu F > m g.
    target = box_scene.target
    jaw_force_n = box_scene.robot.effort_limits[box_scene.robot.hand_indices[0]]
    needed_n = target.mass * 9.81 / (2.0 * target.friction)
    params = ValidationParams(grip_effort_fraction=factor * needed_n / jaw_force_n)
    verdict = validate_grasp(box_scene, side_grasp, params=params)
    assert verdict.success is holds, verdict.reason
    if not holds:
        assert "not lifted" in verdict.reason or "slipped" in verdict.reason


def test_trajectory_that_never_reaches_the_object_lifts_nothing(box_scene):
    verdict = validate_grasp(box_scene, side_grasp_trajectory(box_scene, grasp_offset_m=0.12))
    assert not verdict.success
    assert verdict.reason.startswith("object not lifted")
    assert abs(verdict.lift_height_m) < 1e-3
    assert verdict.palm_lift_m == pytest.approx(LIFT_M, abs=0.005)
    assert verdict.n_contacts == 0


def test_approach_through_the_object_is_reported_as_a_push(box_scene):
    # the grasp point 4 cm beyond the box centre: the hand shoves the box before closing
    verdict = validate_grasp(box_scene, side_grasp_trajectory(box_scene, grasp_offset_m=-0.04, pushes=True))
    assert not verdict.success
    assert verdict.disturbance_m > 0.02
    assert f"the object was pushed {verdict.disturbance_m:.3f} m before the hand closed" in verdict.reason


def test_trajectory_without_a_lift_is_not_judged_held(box_scene, side_grasp):
    end = side_grasp.segment("close").end
    no_lift = Trajectory(
        t=side_grasp.t[: end + 1], q=side_grasp.q[: end + 1], qd=side_grasp.qd[: end + 1],
        qdd=side_grasp.qdd[: end + 1], segments=side_grasp.segments[:3],
    )
    verdict = validate_grasp(box_scene, no_lift, params=ValidationParams(hold_s=0.2))
    assert not verdict.success
    assert verdict.reason.startswith("the trajectory does not lift the hand")


def test_schedule_resamples_dwells_and_squeezes(box_scene, side_grasp):
    robot = box_scene.robot
    params = ValidationParams()
    dt = params.world.time_step_s
    schedule = build_schedule(robot, side_grasp, params)
    close = side_grasp.segment("close")
    t_close_end, duration = side_grasp.t[close.end], side_grasp.duration

    def n(seconds):
        return int(round(seconds / dt))

    assert schedule.start_step == n(params.settle_s)
    assert schedule.grasp_step == n(params.settle_s) + int(np.ceil(t_close_end / dt - 1e-9)) + n(params.grip_dwell_s) - 1
    assert schedule.q_target.shape == (
        schedule.grasp_step + 1 + int(np.ceil((duration - t_close_end) / dt - 1e-9)) + n(params.hold_s),
        robot.n_dof,
    )
    arm = robot.arm_indices
    # resampled arm targets pass through the trajectory's own samples
    q_mid, _, _ = side_grasp.sample(1.0)
    np.testing.assert_allclose(schedule.q_target[schedule.start_step + n(1.0), arm], q_mid[arm], atol=1e-12)
    np.testing.assert_allclose(schedule.q_target[schedule.grasp_step, arm], side_grasp.q[close.end, arm], atol=1e-12)
    np.testing.assert_allclose(schedule.q_target[-1], np.r_[side_grasp.q[-1, arm], 0.0, 0.0], atol=1e-12)
    # the arm stands still while settling, dwelling and holding
    dwell = slice(schedule.grasp_step - n(params.grip_dwell_s) + 1, schedule.grasp_step + 1)
    for still in (slice(0, schedule.start_step), dwell, slice(-n(params.hold_s), None)):
        assert np.all(schedule.qd_target[still] == 0.0)
        assert np.ptp(schedule.q_target[still, arm], axis=0).max() == 0.0
    # jaws: planned values until "close", then towards fully closed (0 m) at the 0.2 m/s limit
    hand = robot.hand_indices
    np.testing.assert_allclose(schedule.q_target[: schedule.close_step, hand], 0.04, atol=1e-12)
    steps = np.diff(schedule.q_target[schedule.close_step :, hand], axis=0)
    assert np.all(steps <= 0.0) and np.all(steps >= -0.2 * dt - 1e-15)
    assert np.all(schedule.q_target[-1, hand] == 0.0)


def test_closing_targets_of_the_parallel_gripper(box_scene):
    direction, limit = closing_targets(box_scene.robot)
    np.testing.assert_array_equal(direction, [-1.0, -1.0])
    np.testing.assert_array_equal(limit, [0.0, 0.0])


def test_bad_trajectories_are_rejected_with_their_field(box_scene, side_grasp):
    no_close = Trajectory(
        t=side_grasp.t, q=side_grasp.q, qd=side_grasp.qd, qdd=side_grasp.qdd,
        segments=(Segment("transit", 0, side_grasp.t.size - 1),),
    )
    with pytest.raises(InputError, match="no segment 'close'"):
        validate_grasp(box_scene, no_close)
    arm_only = Trajectory(
        t=side_grasp.t, q=side_grasp.q[:, :7], qd=side_grasp.qd[:, :7],
        qdd=side_grasp.qdd[:, :7], segments=side_grasp.segments,
    )
    with pytest.raises(InputError, match="trajectory.q: has 7 joints, robot 'panda_gripper' has 9"):
        validate_grasp(box_scene, arm_only)


def test_verdict_round_trips_through_json(held):
    data = json.loads(json.dumps(held.to_dict()))
    assert PhysicsVerdict.from_dict(data) == held
    with pytest.raises(InputError, match="physics: expected keys"):
        PhysicsVerdict.from_dict({**data, "extra": 1})


def test_bad_params_name_the_field():
    with pytest.raises(InputError, match="ValidationParams: hold_s: expected a duration >= 0 s"):
        ValidationParams(hold_s=-1.0)
    with pytest.raises(InputError, match="ValidationParams: min_lift_fraction"):
        ValidationParams(min_lift_fraction=1.5)
    with pytest.raises(InputError, match="WorldParams: time_step_s"):
        WorldParams(time_step_s=0.0)


def test_squeeze_ramp_rises_to_full_torque_at_the_grasp_moment(box_scene, side_grasp):
    params = ValidationParams(grip_start_fraction=0.2)
    schedule = build_schedule(box_scene.robot, side_grasp, params)
    scale = schedule.grip_scale
    assert scale.shape == (schedule.q_target.shape[0],)
    assert np.all(scale[: schedule.close_step] == 1.0) and np.all(scale[schedule.grasp_step :] == 1.0)
    ramp = scale[schedule.close_step : schedule.grasp_step]
    assert ramp[0] == pytest.approx(0.2)
    assert np.all(np.diff(ramp) > 0.0) and ramp[-1] < 1.0
