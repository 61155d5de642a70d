"""Timing a plan on a 2-joint toy: limits, straight pieces, collision re-check (no scene needed)."""

from types import SimpleNamespace

import numpy as np
import pytest

from graspplan.errors import ConfigError
from graspplan.experiment.config import TimingConfig
from graspplan.experiment.timed_plan import (
    JointLimits,
    first_collision,
    joint_limits,
    line_valid,
    straight_pieces,
    time_plan,
)
from graspplan.planning.result import PathSegment, PlanResult, PlanStatus
from graspplan.timing import limit_ratios

LIMITS = JointLimits(velocity=np.array([1.0, 2.0]), acceleration=np.array([4.0, 4.0]), jerk=np.array([40.0, 40.0]),
                     control_rate_hz=200.0, max_deviation=0.01)


def outside_disc(centre, radius):
    return lambda Q: np.linalg.norm(np.asarray(Q) - centre, axis=1) > radius


def everywhere(Q):
    return np.ones(len(Q), dtype=bool)


def test_joint_limits_scale_the_robot_and_take_per_joint_values():
    robot = SimpleNamespace(name="toy", joint_names=("a", "b"), velocity_limits=np.array([2.0, 4.0]),
                            acceleration_limits=np.array([10.0, 20.0]))
    timing = TimingConfig(velocity_scale=0.5, acceleration_scale=0.25, jerk_per_acceleration=8.0,
                          velocity_limits={"b": 3.0}, jerk_limits={"a": 7.0})
    limits = joint_limits(robot, timing)
    np.testing.assert_allclose(limits.velocity, [1.0, 3.0])
    np.testing.assert_allclose(limits.acceleration, [2.5, 5.0])
    np.testing.assert_allclose(limits.jerk, [7.0, 40.0])
    with pytest.raises(ConfigError) as info:
        joint_limits(robot, TimingConfig(acceleration_limits={"c": 1.0}), source="exp.yaml")
    assert info.value.field == "timing.acceleration_limits.c" and "a, b" in info.value.message


def test_straight_pieces_keep_only_the_waypoints_an_obstacle_needs():
    # Waypoints around a disc obstacle at (1, 0): the direct line is blocked, the corner (1, 1) is not.
    waypoints = np.array([[0.0, 0.0], [0.25, 0.5], [0.5, 1.0], [1.0, 1.0], [1.5, 1.0], [1.75, 0.5], [2.0, 0.0]])
    valid = outside_disc(np.array([1.0, 0.0]), 0.6)
    assert not line_valid(waypoints[0], waypoints[-1], valid)
    keep = straight_pieces(waypoints, valid)
    assert keep[0] == 0 and keep[-1] == len(waypoints) - 1 and keep == sorted(keep)
    assert all(line_valid(waypoints[a], waypoints[b], valid) for a, b in zip(keep[:-1], keep[1:]))
    assert keep == [0, 3, 6]
    assert straight_pieces(waypoints, everywhere) == [0, 6]


def plan_result(segments):
    return PlanResult(status=PlanStatus.SOLVED, planner="toy", joint_names=("a", "b"), segments=tuple(segments))


def test_time_plan_respects_the_limits_and_passes_through_the_segment_ends():
    result = plan_result([
        PathSegment("transit", [[0.0, 0.0], [1.0, 0.5], [1.0, 1.5]]),
        PathSegment("approach", [[1.0, 1.5], [1.05, 1.55], [1.1, 1.55]]),
        PathSegment("close", [[1.1, 1.55], [1.1, 1.7]]),
        PathSegment("lift", [[1.1, 1.7], [1.1, 1.8]], attached=True),
    ])
    always = {name: everywhere for name in ("transit", "approach", "close", "lift")}
    trajectory = time_plan(result, always, LIMITS)
    assert [s.label for s in trajectory.segments] == ["transit", "approach", "close", "lift"]
    ratios = limit_ratios(trajectory, LIMITS.velocity, LIMITS.acceleration, LIMITS.jerk)
    assert ratios.velocity <= 1 + 1e-9 and ratios.acceleration <= 1 + 1e-9
    # ruckig segments are jerk-limited (toppra's transit is not, so check them alone)
    for label in ("approach", "close", "lift"):
        s = trajectory.segment(label)
        dt = np.diff(trajectory.t[s.start:s.end + 1])
        jerk = np.abs(np.diff(trajectory.qdd[s.start:s.end + 1], axis=0)) / dt[:, None]
        assert np.all(jerk <= LIMITS.jerk * (1 + 1e-6))
    for segment in result.segments:
        s = trajectory.segment(segment.name)
        np.testing.assert_allclose(trajectory.q[s.start], segment.waypoints[0], atol=1e-9)
        np.testing.assert_allclose(trajectory.q[s.end], segment.waypoints[-1], atol=1e-9)
        np.testing.assert_allclose(trajectory.qd[s.end], 0.0, atol=1e-9)  # rest at every junction
    np.testing.assert_allclose(np.diff(trajectory.t), 1 / LIMITS.control_rate_hz, rtol=1e-6)
    # the approach is one straight piece: every sample on the line between its ends
    s = trajectory.segment("approach")
    q = trajectory.q[s.start:s.end + 1]
    a, b = q[0], q[-1]
    u = (b - a) / np.linalg.norm(b - a)
    off_line = (q - a) - np.outer((q - a) @ u, u)
    assert np.max(np.linalg.norm(off_line, axis=1)) < 1e-9


def test_first_collision_reports_the_segment_and_time_and_skips_junction_samples():
    result = plan_result([PathSegment("transit", [[0.0, 0.0], [1.0, 0.0]]),
                          PathSegment("lift", [[1.0, 0.0], [1.0, 1.0]])])
    always = {"transit": everywhere, "lift": everywhere}
    trajectory = time_plan(result, always, LIMITS)
    assert first_collision(trajectory, always) is None
    # the lift's test rejects its own start (the junction): not a collision, the transit owns it
    not_at_start = {"transit": everywhere, "lift": lambda Q: Q[:, 1] > 0.0}
    assert first_collision(trajectory, not_at_start) is None
    blocked = {"transit": everywhere, "lift": lambda Q: Q[:, 1] < 0.5}
    label, t = first_collision(trajectory, blocked)
    k = int(np.flatnonzero(trajectory.q[:, 1] >= 0.5)[0])
    assert label == "lift" and t == trajectory.t[k]
