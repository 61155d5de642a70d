import re

import numpy as np
import pytest
import ruckig

from graspplan.errors import InputError
from graspplan.timing import check_limits, jerk_limited, limit_ratios, polyline_distance, stop

from .common import PANDA_ACC, PANDA_JERK, PANDA_VEL, SLACK


def distance_from_line(q, start, goal):
    unit = (goal - start) / np.linalg.norm(goal - start)
    relative = q - start
    return np.linalg.norm(relative - np.outer(relative @ unit, unit), axis=1)


@pytest.mark.parametrize("seed", range(8))
def test_random_segments_stay_on_the_line_and_within_limits(seed):
    rng = np.random.default_rng(seed)
    start = rng.uniform(-2.0, 2.0, 7)
    goal = start + rng.normal(scale=[0.02, 0.1, 0.5][seed % 3], size=7)
    # Limits not proportional to one another, where ruckig's phase synchronisation often fails.
    vel, acc, jerk = (limit * rng.uniform(0.3, 3.0, 7) for limit in (PANDA_VEL, PANDA_ACC, PANDA_JERK))
    # Every other case starts moving toward the goal at half the allowed speed.
    direction = (goal - start) / np.abs(goal - start).max()
    qd_start = 0.5 * direction * vel.min() if seed % 2 else None
    trajectory = jerk_limited(start, goal, vel, acc, jerk, control_rate_hz=1000.0, qd_start=qd_start,
                              label="approach")
    assert distance_from_line(trajectory.q, start, goal).max() <= 1e-9
    assert check_limits(trajectory, vel, acc, jerk) <= 1.0 + SLACK
    np.testing.assert_array_equal(trajectory.q[[0, -1]], [start, goal])
    np.testing.assert_array_equal(trajectory.qd[-1], 0.0)
    np.testing.assert_allclose(trajectory.qd[0], 0.0 if qd_start is None else qd_start, atol=1e-12)
    np.testing.assert_allclose(np.diff(trajectory.t), 1e-3, rtol=1e-9)
    # A fast start may overshoot the goal along the line; the overshoot is what is reported.
    sampled = polyline_distance(trajectory.q, np.array([start, goal])).max()
    assert sampled <= trajectory.max_deviation + 1e-12
    assert trajectory.max_deviation <= sampled + 1e-5  # the turning point lies between samples
    if qd_start is None:
        assert trajectory.max_deviation <= 1e-9
    assert trajectory.segments[0].label == "approach"


def ruckig_phase_synchronised(start, goal, vel, acc, jerk):
    """ruckig's own multi-DoF phase-synchronised motion: (duration, largest distance from the line)."""
    n = len(start)
    request = ruckig.InputParameter(n)
    request.current_position, request.target_position = start, goal
    request.max_velocity, request.max_acceleration, request.max_jerk = vel, acc, jerk
    request.synchronization = ruckig.Synchronization.Phase
    motion = ruckig.Trajectory(n)
    assert ruckig.Ruckig(n).calculate(request, motion) == ruckig.Result.Working
    q = np.array([motion.at_time(t)[0] for t in np.linspace(0.0, motion.duration, 501)])
    return motion.duration, distance_from_line(q, np.asarray(start), np.asarray(goal)).max()


def test_as_fast_as_ruckig_phase_synchronisation_where_that_stays_on_the_line():
    rng = np.random.default_rng(11)
    for _ in range(5):
        start = rng.uniform(-2.0, 2.0, 7)
        goal = start + rng.normal(scale=0.3, size=7)
        duration, off_line = ruckig_phase_synchronised(start, goal, PANDA_VEL, PANDA_ACC, PANDA_JERK)
        assert off_line < 1e-9
        ours = jerk_limited(start, goal, PANDA_VEL, PANDA_ACC, PANDA_JERK, control_rate_hz=1000.0)
        assert duration - 1e-9 <= ours.duration <= duration + 1e-3 + 1e-9  # rounded up to a period


def test_stays_on_the_line_where_ruckig_phase_synchronisation_does_not():
    start, goal = np.zeros(2), np.array([-0.7, 0.4])
    vel, acc, jerk = [1.1, 0.6], [1.7, 6.8], [25.0, 3.0]
    _, off_line = ruckig_phase_synchronised(start, goal, vel, acc, jerk)
    assert off_line > 0.01  # ruckig fell back to time synchronisation
    ours = jerk_limited(start, goal, vel, acc, jerk)
    assert distance_from_line(ours.q, start, goal).max() <= 1e-9
    assert check_limits(ours, vel, acc, jerk) <= 1.0 + SLACK


def test_long_one_joint_move_reaches_every_limit():
    trajectory = jerk_limited([0.0], [3.0], [1.0], [2.0], [10.0], control_rate_hz=1000.0)
    ratios = limit_ratios(trajectory, [1.0], [2.0], [10.0])
    assert min(ratios.velocity, ratios.acceleration, ratios.jerk) >= 0.99
    # Jerk phases of a/j = 0.2 s, so T = L/v + v/a + a/j = 3 + 0.5 + 0.2 s, rounded up to a period.
    assert trajectory.duration == pytest.approx(3.7, abs=1e-3)


def test_derivatives_agree_with_finite_differences():
    trajectory = jerk_limited(np.zeros(3), [0.3, -0.2, 0.1], PANDA_VEL[:3], PANDA_ACC[:3], PANDA_JERK[:3],
                              control_rate_hz=1000.0)
    h = 1e-3
    # The jerk is piecewise constant, so central differences err by at most ~ h * jerk step.
    central_qd = (trajectory.q[2:] - trajectory.q[:-2]) / (2 * h)
    central_qdd = (trajectory.qd[2:] - trajectory.qd[:-2]) / (2 * h)
    np.testing.assert_allclose(central_qd, trajectory.qd[1:-1], atol=h**2 * PANDA_JERK.max())
    np.testing.assert_allclose(central_qdd, trajectory.qdd[1:-1], atol=h * PANDA_JERK.max())


def test_start_velocity_away_from_the_goal_overshoots_on_the_line_and_reports_it():
    start, goal = np.zeros(2), np.array([0.1, 0.1])
    trajectory = jerk_limited(start, goal, [1.0, 1.0], [5.0, 5.0], [50.0, 50.0], qd_start=[-0.5, -0.5])
    assert distance_from_line(trajectory.q, start, goal).max() <= 1e-9
    behind = -np.min(trajectory.q[:, 0]) * np.sqrt(2)  # how far it went past the start
    assert behind > 0.01
    assert behind <= trajectory.max_deviation <= behind + 1e-5


def test_same_start_and_goal_at_rest_is_one_sample():
    trajectory = jerk_limited([0.1, 0.2], [0.1, 0.2], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0], label="close")
    assert trajectory.t.tolist() == [0.0] and trajectory.segments[0].label == "close"


@pytest.mark.parametrize(
    ("kwargs", "field", "message"),
    [
        ({"qd_start": [0.1, 0.0]}, "qd_start", "parallel to q_goal - q_start"),
        ({"qdd_start": [0.0, 0.3]}, "qdd_start", "parallel"),
        ({"qd_start": [3.0, 3.0]}, "qd_start", "beyond its limit"),
        ({"q_goal": [0.0, 0.0], "qd_start": [0.1, 0.1]}, "qd_start", "cannot stop on the spot"),
        ({"q_goal": [1.0, 1.0, 1.0]}, "q_goal", "expected shape (2,)"),
        ({"q_start": [[0.0, 0.0]]}, "q_start", "expected shape (n,)"),
        ({"jerk_limits": [1.0, 0.0]}, "jerk_limits", "expected every limit > 0"),
        ({"control_rate_hz": -5.0}, "control_rate_hz", "expected a finite number > 0"),
    ],
)
def test_bad_input_names_the_argument(kwargs, field, message):
    arguments = {"q_start": [0.0, 0.0], "q_goal": [1.0, 1.0], "velocity_limits": [1.0, 1.0],
                 "acceleration_limits": [1.0, 1.0], "jerk_limits": [10.0, 10.0]}
    arguments.update(kwargs)
    with pytest.raises(InputError, match=re.escape(message)) as info:
        jerk_limited(**arguments)
    assert info.value.field == field


def test_stop_worked_example():
    # Braking from 1 rad/s at a = 2 rad/s^2, j = 10 rad/s^3: 0.2 s jerk ramps around 0.3 s at -a:
    # 0.7 s, and by symmetry of the speed profile 1 rad/s * 0.7 s / 2 = 0.35 rad.
    trajectory = stop([0.0], [1.0], [1.0], [2.0], [10.0], label="stop")
    assert trajectory.duration == pytest.approx(0.7, abs=1e-9)
    assert trajectory.q[-1, 0] == pytest.approx(0.35, abs=1e-9)
    np.testing.assert_array_equal(trajectory.qd[[0, -1], 0], [1.0, 0.0])
    assert trajectory.max_deviation == 0.0


def test_stop_keeps_to_the_line_of_the_velocity():
    rng = np.random.default_rng(4)
    q = rng.uniform(-2.0, 2.0, 7)
    qd = rng.normal(size=7)
    qd *= 0.8 * np.min(PANDA_VEL / np.abs(qd))
    trajectory = stop(q, qd, PANDA_VEL, PANDA_ACC, PANDA_JERK, qdd=-0.3 * qd)
    assert distance_from_line(trajectory.q, q, q + qd).max() <= 1e-9
    assert check_limits(trajectory, PANDA_VEL, PANDA_ACC, PANDA_JERK) <= 1.0 + SLACK
    assert np.all(trajectory.qd @ qd >= 0.0) and trajectory.max_deviation == 0.0
    np.testing.assert_array_equal(trajectory.qd[-1], 0.0)


def test_stop_from_rest_and_bad_input():
    assert stop([0.1, 0.2], [0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]).t.tolist() == [0.0]
    for kwargs, field in (({"qdd": [0.5, 0.0]}, "qdd"), ({"qd": [2.0, 2.0]}, "qd")):
        arguments = {"q": [0.0, 0.0], "qd": [0.5, 0.5], "velocity_limits": [1.0, 1.0],
                     "acceleration_limits": [1.0, 1.0], "jerk_limits": [1.0, 1.0], **kwargs}
        with pytest.raises(InputError) as info:
            stop(**arguments)
        assert info.value.field == field and str(info.value).startswith(f"stop: {field}: ")
