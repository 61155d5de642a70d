"""The schedule: the plan's own motion resampled to the simulation step (rule 4)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from graspplan.robot import load_robot
from graspplan.sim.schedule import build_schedule, closing_directions

from .conftest import side_grasp_trajectory

DT = 1.0 / 240.0


def schedule_of(robot, trajectory, **changes):
    settings = dict(dt=DT, settle_s=0.25, grip_dwell_s=0.5, overshoot_fraction=0.005, squeeze_start_fraction=0.3)
    return build_schedule(robot, trajectory, **{**settings, **changes})


@pytest.fixture(scope="module")
def side_grasp(box_scene):
    return side_grasp_trajectory(box_scene)


def test_schedule_resamples_the_arm_and_waits_while_settling_and_dwelling(box_scene, side_grasp):
    robot = box_scene.robot
    schedule = schedule_of(robot, side_grasp)
    close = side_grasp.segment("close")
    t_close_end, duration = side_grasp.t[close.end], side_grasp.duration

    def n(seconds):
        return int(round(seconds / DT))

    assert schedule.start_step == n(0.25)
    assert schedule.grasp_step == n(0.25) + int(np.ceil(t_close_end / DT - 1e-9)) + n(0.5) - 1
    assert schedule.n_steps == schedule.grasp_step + 1 + int(np.ceil((duration - t_close_end) / DT - 1e-9))
    arm = robot.arm_indices
    q_mid, _, _ = side_grasp.sample(1.0)  # targets pass through the trajectory's own interpolation
    np.testing.assert_allclose(schedule.q_arm[schedule.start_step + n(1.0)], q_mid[arm], atol=1e-12)
    np.testing.assert_allclose(schedule.q_arm[schedule.grasp_step], side_grasp.q[close.end, arm], atol=1e-12)
    np.testing.assert_allclose(schedule.q_arm[-1], side_grasp.q[-1, arm], atol=1e-12)
    dwell = slice(schedule.grasp_step - n(0.5) + 1, schedule.grasp_step + 1)
    for still in (slice(0, schedule.start_step), dwell):
        assert np.all(schedule.qd_arm[still] == 0.0)
        assert np.ptp(schedule.q_arm[still], axis=0).max() == 0.0


def test_the_hand_follows_the_plans_own_actuator_values_then_overshoots(box_scene, side_grasp):
    robot = box_scene.robot
    hand = robot.hand
    schedule = schedule_of(robot, side_grasp)
    close = side_grasp.segment("close")
    # before "close": exactly the plan's u (the open jaws, 0.04 m)
    np.testing.assert_allclose(schedule.u_hand[: schedule.close_step], 0.04, atol=1e-12)
    # after: the plan's closed u (the pinch pre-shape) plus 0.5% of the range along the closing way (-1)
    u_closed = hand.contract(side_grasp.q[close.end, robot.hand_indices])
    np.testing.assert_allclose(schedule.u_hand[schedule.grasp_step :, 0], u_closed[0] - 0.005 * 0.04, atol=1e-12)
    # the overshoot ramps in over the close segment: targets never pass the plan by more than it
    tau = side_grasp.t[close.start : close.end + 1]
    u_plan = np.array([hand.contract(q[robot.hand_indices]) for q in side_grasp.sample(tau)[0]])
    assert np.all(np.diff(schedule.u_hand[:, 0]) <= 1e-12)  # closing monotonically
    assert schedule.u_hand[:, 0].min() >= u_plan.min() - 0.005 * 0.04 - 1e-12


def test_a_plan_that_never_closes_never_commands_more_than_the_overshoot(box_scene, side_grasp):
    robot = box_scene.robot
    close = side_grasp.segment("close")
    q, qd = side_grasp.q.copy(), side_grasp.qd.copy()
    q[close.start :, robot.hand_indices] = q[close.start, robot.hand_indices]  # stays open
    qd[close.start :, robot.hand_indices] = 0.0
    schedule = schedule_of(robot, dataclasses.replace(side_grasp, q=q, qd=qd))
    np.testing.assert_allclose(schedule.u_hand.min(), 0.04 - 0.005 * 0.04, atol=1e-12)


def test_spread_gets_no_overshoot_and_the_flexions_do():
    robot = load_robot("panda_barrett")
    np.testing.assert_array_equal(closing_directions(robot.hand), [0.0, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(closing_directions(load_robot("panda_gripper").hand), [-1.0])


def test_squeeze_ramp_rises_to_full_at_the_grasp_moment(box_scene, side_grasp):
    schedule = schedule_of(box_scene.robot, side_grasp, squeeze_start_fraction=0.2)
    scale = schedule.effort_scale
    assert scale.shape == (schedule.n_steps,)
    assert np.all(scale[: schedule.close_step] == 1.0) and np.all(scale[schedule.grasp_step :] == 1.0)
    ramp = scale[schedule.close_step : schedule.grasp_step]
    assert ramp[0] == pytest.approx(0.2)
    assert np.all(np.diff(ramp) > 0.0) and ramp[-1] < 1.0


def test_hand_motors_hold_the_preshape_at_their_limits_until_close_then_squeeze(box_scene, side_grasp):
    from graspplan.sim.world import actuator_effort_limits

    robot = box_scene.robot
    schedule = schedule_of(robot, side_grasp, squeeze_start_fraction=0.3)
    limits = actuator_effort_limits(robot)
    squeeze = 0.05 * limits
    for step in (0, schedule.start_step, schedule.close_step - 1):
        np.testing.assert_array_equal(schedule.hand_effort(step, squeeze, limits), limits)
    np.testing.assert_allclose(schedule.hand_effort(schedule.close_step, squeeze, limits), 0.3 * squeeze)
    for step in (schedule.grasp_step, schedule.n_steps - 1):
        np.testing.assert_allclose(schedule.hand_effort(step, squeeze, limits), squeeze)
    # the plan's own u is the target without the overshoot
    np.testing.assert_allclose(schedule.u_hand[-1] - schedule.u_plan[-1], -0.005 * 0.04, atol=1e-12)


@pytest.mark.parametrize("name, expected", [
    ("panda_gripper", [0]),
    ("panda_barrett", [1, 2, 3]),                # the three flexions, not the spread
    ("panda_allegro", [1, 5, 9, 14]),            # each finger's first flexion, the thumb's flex1
    ("panda_salisbury", [1, 4, 7]),              # each finger's proximal joint
])
def test_each_finger_squeezes_with_the_closing_actuator_that_moves_most_of_it(name, expected):
    from graspplan.sim.schedule import squeezing_actuators

    hand = load_robot(name).hand
    assert np.flatnonzero(squeezing_actuators(hand)).tolist() == expected


def test_a_touching_finger_squeezes_at_its_knuckle_and_holds_its_other_joints():
    from graspplan.sim.schedule import SqueezeOnContact
    from graspplan.sim.world import actuator_effort_limits

    robot = load_robot("panda_allegro")
    hand = robot.hand
    names = hand.actuated_names
    closes = closing_directions(hand) != 0.0  # every flexion closes, no twist
    limits = actuator_effort_limits(robot)
    squeeze = SqueezeOnContact(hand, closes, limits)
    squeeze.touch(frozenset({"link_3.0_tip"}))  # the index fingertip
    index = [names.index(n) for n in ("index_flex1", "index_flex2", "index_flex3")]
    assert np.flatnonzero(squeeze.squeezing).tolist() == index[:1]
    assert np.flatnonzero(squeeze.holding).tolist() == index[1:]
    u_hand = np.full(hand.n_actuated, 0.5)
    u_plan = np.full(hand.n_actuated, 0.4)
    targets = squeeze.targets(u_hand, u_plan)
    assert targets[index[0]] == hand.u_upper[index[0]]  # closes on towards its limit
    np.testing.assert_array_equal(targets[index[1:]], 0.4)  # holds the plan's value, no overshoot
    others = np.setdiff1d(np.arange(hand.n_actuated), index)
    np.testing.assert_array_equal(targets[others], 0.5)
    effort = np.full(hand.n_actuated, 0.01)
    efforts = squeeze.efforts(effort)
    assert efforts[index[0]] == 0.01  # the squeeze: the plan's effort
    np.testing.assert_array_equal(efforts[index[1:]], limits[index[1:]])  # a position hold: stiff
    twist = names.index("index_twist")
    assert efforts[twist] == limits[twist]  # not closed by the plan: held at its limit
    middle = names.index("middle_flex1")
    assert efforts[middle] == 0.01  # closing, not touching yet: still the squeeze effort
