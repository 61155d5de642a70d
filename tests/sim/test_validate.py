"""The verdict on real pybullet grasps of a box: held, slipping out, never happening; the plan checks
(rule 1); perturbed trials; the verdict's JSON form."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.sim import PhysicsVerdict, ValidationParams, WorldParams, actuator_effort_limits, validate_grasp
from graspplan.sim.hold_tests import InHandLimits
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


def test_side_grasp_of_a_box_holds_through_every_test(held, side_grasp):
    assert held.success, held.reason
    assert held.reason == "held" and held.engine == "pybullet"
    assert held.penetration_m == 0.0 and held.penetration == ""
    assert held.push_m < 0.001 and held.push_deg < 1.0  # the approach did not touch the box
    assert held.lift_height_m == pytest.approx(LIFT_M, abs=0.01)
    assert held.palm_lift_m == pytest.approx(LIFT_M, abs=0.005)
    assert held.n_touching_links == 2 and held.n_contacts >= 2  # both jaws
    by_name = {t.name: t for t in held.tests}
    assert list(by_name) == ["lift_hold", "gravity_6dir", "shake", "transport"]
    for name in ("lift_hold", "gravity_6dir", "shake"):
        assert by_name[name].held, by_name[name].reason
        assert by_name[name].worst_slip_m < 0.005 and by_name[name].worst_rotation_deg < 3.0
    assert (by_name["gravity_6dir"].parts, by_name["gravity_6dir"].parts_held) == (6, 6)
    assert (by_name["shake"].parts, by_name["shake"].parts_held) == (3, 3)
    # the tests run one after the other on the verdict's clock, from the end of the lift
    starts = [t.t_start_s for t in held.tests]
    lift_s = side_grasp.duration - side_grasp.t[side_grasp.segment("close").end]
    assert starts[0] == pytest.approx(dict(held.moments)["grasp"] + lift_s, abs=1.0 / 240.0)
    for before, after in zip(held.tests, held.tests[1:]):
        assert after.t_start_s == pytest.approx(before.t_start_s + before.simulated_s)
    assert by_name["lift_hold"].simulated_s == pytest.approx(2.0)
    assert by_name["gravity_6dir"].simulated_s == pytest.approx(6.0)


def test_three_finger_hand_holds_the_box_from_above(box_scene_barrett):
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = R_TOP  # finger 3 opposes fingers 1 and 2 across the box (along x)
    T_world_grasp[:3, 3] = [0.5, 0.0, 0.10]  # 2 cm below the top face
    verdict = validate_grasp(box_scene_barrett, grasp_trajectory(box_scene_barrett, T_world_grasp))
    assert verdict.success, verdict.reason
    assert verdict.lift_height_m == pytest.approx(LIFT_M, abs=0.01)
    assert verdict.n_touching_links >= 3


def test_same_inputs_give_the_same_verdict(box_scene, side_grasp, held):
    assert validate_grasp(box_scene, side_grasp) == held


def test_frictionless_box_slips_out_of_the_jaws(box_scene, side_grasp):
    verdict = validate_grasp(with_target(box_scene, friction=0.0), side_grasp)
    assert not verdict.success
    assert verdict.reason.startswith("lift_hold: the object moved")
    assert verdict.lift_height_m < 0.01
    assert verdict.test("gravity_6dir").reason.startswith("not run: the object was not held through the lift")


@pytest.mark.parametrize("factor, holds", [(2.0, True), (0.5, False)])
def test_squeeze_needed_matches_coulomb_friction(box_scene, side_grasp, factor, holds):
    # Two jaws squeezing with force F hold a weight m g by friction iff 2 mu F > m g.
    target = box_scene.target
    jaw_force_n = actuator_effort_limits(box_scene.robot)[0]
    needed_n = target.mass * 9.81 / (2.0 * target.friction)
    params = ValidationParams(squeeze_effort_fraction=factor * needed_n / jaw_force_n)
    verdict = validate_grasp(box_scene, side_grasp, params=params)
    assert verdict.success is holds, verdict.reason
    if not holds:
        assert verdict.reason.startswith("lift_hold")
    # the caller's per-actuator efforts (issue 11's J^T f) are the same squeeze as the fraction
    assert validate_grasp(box_scene, side_grasp, squeeze_effort=[factor * needed_n]) == verdict


def test_trajectory_that_never_reaches_the_object_lifts_nothing(box_scene):
    verdict = validate_grasp(box_scene, side_grasp_trajectory(box_scene, grasp_offset_m=0.12))
    assert not verdict.success
    assert verdict.reason.startswith("lift_hold: the object moved")
    assert abs(verdict.lift_height_m) < 1e-3
    assert verdict.palm_lift_m == pytest.approx(LIFT_M, abs=0.005)
    assert verdict.n_contacts == 0


def test_approach_through_the_object_is_a_push_before_closing(box_scene):
    # the grasp point 4 cm beyond the box centre: the hand shoves the box before closing
    verdict = validate_grasp(box_scene, side_grasp_trajectory(box_scene, grasp_offset_m=-0.04, pushes=True))
    assert not verdict.success
    assert verdict.push_m > 0.02
    assert verdict.reason.startswith(f"pushed before closing: the object moved {verdict.push_m * 1000:.1f} mm")
    assert verdict.tests == ()  # nothing after the push is judged


def test_trajectory_without_a_lift_is_not_judged_held(box_scene, side_grasp):
    end = side_grasp.segment("close").end
    no_lift = Trajectory(
        t=side_grasp.t[: end + 1], q=side_grasp.q[: end + 1], qd=side_grasp.qd[: end + 1],
        qdd=side_grasp.qdd[: end + 1], segments=side_grasp.segments[:3],
    )
    verdict = validate_grasp(box_scene, no_lift)
    assert not verdict.success
    assert verdict.reason.startswith("no lift: the palm rose")


def _with_q(trajectory, q):
    return dataclasses.replace(trajectory, q=q)


def test_plans_that_do_not_match_the_scene_are_bad_input(box_scene, side_grasp):
    no_close = dataclasses.replace(side_grasp, segments=(Segment("transit", 0, side_grasp.t.size - 1),))
    with pytest.raises(InputError, match="no segment 'close'"):
        validate_grasp(box_scene, no_close)
    arm_only = Trajectory(t=side_grasp.t, q=side_grasp.q[:, :7], qd=side_grasp.qd[:, :7], qdd=side_grasp.qdd[:, :7],
                          segments=side_grasp.segments)
    with pytest.raises(InputError, match="trajectory.q: has 7 joints, robot 'panda_gripper' has 9"):
        validate_grasp(box_scene, arm_only)
    q = side_grasp.q.copy()
    q[40, 3] = box_scene.robot.upper[3] + 0.01
    with pytest.raises(InputError, match=r"trajectory.q\[40\]: joint panda_joint4 = .* is outside its limits"):
        validate_grasp(box_scene, _with_q(side_grasp, q))
    q = side_grasp.q.copy()
    q[10, 8] -= 0.005  # one jaw without the other: no single actuator value gives these joints
    with pytest.raises(InputError, match=r"trajectory.q\[10\]: the hand joints break the hand's coupling"):
        validate_grasp(box_scene, _with_q(side_grasp, q))
    elsewhere = dataclasses.replace(box_scene, q_start=side_grasp.q[30])  # another scene's start
    with pytest.raises(InputError, match=r"trajectory.q\[0\]: the trajectory does not start at the scene's start"):
        validate_grasp(elsewhere, side_grasp)
    with pytest.raises(InputError, match="squeeze_effort: expected 1 efforts"):
        validate_grasp(box_scene, side_grasp, squeeze_effort=[2.0 * actuator_effort_limits(box_scene.robot)[0]])
    for trials in (0, -1, 1.5):
        with pytest.raises(InputError, match="trials: expected an integer >= 1"):
            validate_grasp(box_scene, side_grasp, trials=trials)


def test_a_start_in_a_pre_shape_is_the_start(box_scene, side_grasp):
    # the planner may put the hand in a pre-shape before the arm moves: still the scene's start
    hand = box_scene.robot.hand
    q_start = box_scene.q_start.copy()
    q_start[box_scene.robot.hand_indices] = hand.expand(hand.preshapes["pinch"])
    from graspplan.sim.validate import check_plan

    check_plan(dataclasses.replace(box_scene, q_start=q_start), side_grasp)  # side_grasp starts open


def test_perturbed_trials_follow_coulomb_friction(box_scene, side_grasp):
    """A squeeze 1.2 x what friction needs holds nominally; a trial holds when its friction and
    mass scales leave enough friction (1.2 f / m > 1), up to the simulation's slack, and the draws
    come from the seed."""
    target = box_scene.target
    needed_n = target.mass * 9.81 / (2.0 * target.friction)
    params = ValidationParams(squeeze_effort_fraction=1.2 * needed_n / actuator_effort_limits(box_scene.robot)[0])
    verdict = validate_grasp(box_scene, side_grasp, params=params, trials=7, seed=3)
    assert verdict.success, verdict.reason
    assert len(verdict.trials) == 6
    assert verdict.robust_hold_rate == sum(t.held for t in verdict.trials) / 6
    margins = [1.2 * t.friction_scale / t.mass_scale for t in verdict.trials]
    assert min(margins) < 1.0 < max(margins)  # the draw covers both sides
    for trial, margin in zip(verdict.trials, margins):
        assert trial.held is (margin > 1.0) or abs(margin - 1.0) < 0.1, (trial, margin)
        assert np.all(np.abs(trial.shift_m) <= 0.005) and abs(trial.turn_deg) <= 5.0
    again = validate_grasp(box_scene, side_grasp, params=params, trials=2, seed=3)
    assert again.trials == verdict.trials[:1]  # the same seed draws the same perturbations


def test_verdict_round_trips_through_json(box_scene, side_grasp):
    verdict = validate_grasp(box_scene, side_grasp, trials=2)
    data = json.loads(json.dumps(verdict.to_dict(), allow_nan=False))
    assert PhysicsVerdict.from_dict(data) == verdict
    with pytest.raises(InputError, match="physics: expected keys"):
        PhysicsVerdict.from_dict({**data, "extra": 1})
    with pytest.raises(InputError, match=r"physics.tests\[0\]: expected keys"):
        PhysicsVerdict.from_dict({**data, "tests": [{"name": "lift_hold"}]})


def test_bad_params_name_the_field():
    with pytest.raises(InputError, match="ValidationParams: hold_s: expected a duration >= 0 s"):
        ValidationParams(hold_s=-1.0)
    with pytest.raises(InputError, match="ValidationParams: squeeze_effort_fraction: expected a fraction"):
        ValidationParams(squeeze_effort_fraction=1.5)
    with pytest.raises(InputError, match="ValidationParams: engine: unknown engine 'bullet'; engines: pybullet, mujoco"):
        ValidationParams(engine="bullet")
    with pytest.raises(InputError, match="InHandLimits: max_slip_m"):
        InHandLimits(0.0, 10.0)
    with pytest.raises(InputError, match="WorldParams: time_step_s"):
        WorldParams(time_step_s=0.0)


def test_moments_on_the_plans_clock(held, side_grasp):
    """Settle and dwell take no time on the plan's clock; the hold tests follow its end."""
    close = side_grasp.segment("close")
    moments = dict(held.plan_moments(side_grasp))
    assert moments["trajectory"] == 0.0
    assert moments["close"] == pytest.approx(side_grasp.t[close.start], abs=1.0 / 240.0)
    assert moments["grasp"] == pytest.approx(side_grasp.t[close.end], abs=1.0 / 240.0)
    t = side_grasp.duration
    for test in held.tests:
        assert moments[test.name] == pytest.approx(t)
        t += test.simulated_s


def test_the_run_holds_the_hand_at_its_limits_before_close_and_squeezes_with_the_given_effort(
        box_scene, side_grasp, monkeypatch):
    from graspplan.sim.bullet_world import BulletWorld
    from graspplan.sim.validate import replay_schedule

    robot = box_scene.robot
    limits = actuator_effort_limits(robot)
    needed_n = box_scene.target.mass * 9.81 / (2.0 * box_scene.target.friction)
    squeeze = np.array([3.0 * needed_n])  # well below the jaw's limit
    assert squeeze[0] < 0.5 * limits[0]
    commanded = []
    command = BulletWorld.command

    def recording(self, q_arm, qd_arm, u_hand, u_effort):
        commanded.append(np.array(u_effort, dtype=float))
        command(self, q_arm, qd_arm, u_hand, u_effort)

    monkeypatch.setattr(BulletWorld, "command", recording)
    verdict = validate_grasp(box_scene, side_grasp, squeeze_effort=squeeze)
    assert verdict.success, verdict.reason
    params = ValidationParams()
    schedule = replay_schedule(robot, side_grasp, params)
    steps = np.array(commanded[1 : 1 + schedule.n_steps])  # the first command is reset's
    np.testing.assert_array_equal(steps[: schedule.close_step], np.tile(limits, (schedule.close_step, 1)))
    assert steps[schedule.close_step, 0] == pytest.approx(params.squeeze_start_fraction * squeeze[0])
    np.testing.assert_allclose(steps[schedule.grasp_step :], squeeze[0])  # the lift: the plan's squeeze
