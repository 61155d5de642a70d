import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.timing import Segment, Trajectory, check_limits, concatenate, jerk_limited, time_optimal

from .common import PANDA_ACC, PANDA_JERK, PANDA_VEL, SLACK, random_path


def grasp_motion():
    waypoints = random_path(np.random.default_rng(3), 6)
    pregrasp = waypoints[-1]
    grasp = pregrasp + np.array([0.0, 0.05, 0.0, -0.08, 0.0, 0.03, 0.0])
    lifted = grasp + np.array([0.0, -0.1, 0.0, 0.05, 0.0, 0.0, 0.0])
    parts = [
        time_optimal(waypoints, PANDA_VEL, PANDA_ACC),
        jerk_limited(pregrasp, grasp, PANDA_VEL, PANDA_ACC, PANDA_JERK),
        Trajectory.at_rest(grasp, "motion"),
        jerk_limited(grasp, lifted, PANDA_VEL, PANDA_ACC, PANDA_JERK),
    ]
    return parts, concatenate(parts, ["transit", "approach", "close", "lift"])


def test_segments_time_and_samples_line_up():
    parts, joined = grasp_motion()
    assert len(joined.t) == sum(len(p.t) for p in parts) - (len(parts) - 1)
    assert joined.duration == pytest.approx(sum(p.duration for p in parts), abs=1e-12)
    np.testing.assert_allclose(np.diff(joined.t), 1e-3, rtol=1e-6)  # one control rate throughout
    ends = np.cumsum([len(p.t) - 1 for p in parts])
    assert joined.segments == (Segment("transit", 0, ends[0]), Segment("approach", ends[0], ends[1]),
                               Segment("close", ends[1], ends[2]), Segment("lift", ends[2], ends[3]))
    approach = joined.segment("approach")
    np.testing.assert_array_equal(joined.q[approach.start:approach.end + 1], parts[1].q)
    np.testing.assert_array_equal(joined.qdd[approach.end + 1:], parts[3].qdd[1:])
    assert joined.max_deviation == parts[0].max_deviation
    assert check_limits(joined, PANDA_VEL, PANDA_ACC) <= 1.0 + SLACK


def test_nested_concatenation_keeps_the_segments():
    parts, joined = grasp_motion()
    first = concatenate(parts[:2], ["transit", "approach"])
    again = concatenate([first, concatenate(parts[2:], ["close", "lift"])])
    assert again.segments == joined.segments
    np.testing.assert_array_equal(again.q, joined.q)


def test_gap_at_a_junction_is_refused():
    a = jerk_limited([0.0], [1.0], [1.0], [1.0], [1.0])
    b = jerk_limited([1.1], [0.0], [1.0], [1.0], [1.0])
    with pytest.raises(InputError, match=r"concatenate: trajectories\[1\]: does not start at rest"):
        concatenate([a, b], ["x", "y"])


def test_moving_junction_is_refused():
    a = jerk_limited([0.0], [1.0], [1.0], [1.0], [1.0])
    b = jerk_limited([1.0], [2.0], [1.0], [1.0], [1.0], qd_start=[0.5])
    with pytest.raises(InputError, match="speeds 0 and 0.5"):
        concatenate([a, b], ["x", "y"])


@pytest.mark.parametrize(("trajectories", "labels", "field"), [([], None, "trajectories"),
                                                              (["not a trajectory"], None, "trajectories"),
                                                              (None, ["only one"], "labels")])
def test_bad_arguments(trajectories, labels, field):
    if trajectories is None:
        trajectories = [Trajectory.at_rest(np.zeros(2), "a")] * 2
    with pytest.raises(InputError) as info:
        concatenate(trajectories, labels)
    assert info.value.field == field


def test_a_single_trajectory_is_its_own_concatenation():
    part = jerk_limited([0.0, 0.0], [0.1, 0.2], [1.0, 1.0], [1.0, 1.0], [10.0, 10.0], label="approach")
    alone = concatenate([part])
    assert alone.segments == part.segments
    np.testing.assert_array_equal(alone.q, part.q)
    assert concatenate([part], ["lift"]).segments == (Segment("lift", 0, len(part.t) - 1),)
