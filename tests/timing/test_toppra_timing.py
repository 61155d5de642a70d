import numpy as np
import pytest
from toppra import ParametrizeConstAccel
from toppra.algorithm import TOPPRA
from toppra.constraint import JointAccelerationConstraint, JointVelocityConstraint

from graspplan.errors import InputError
from graspplan.timing import BlendedPath, check_limits, limit_ratios, polyline_distance, time_optimal
from graspplan.timing.toppra_timing import IntervalVelocityConstraint, PathVelocityProfile, _optimal_profile, _sample

from .common import PANDA_ACC, PANDA_VEL, SLACK, random_path


def test_one_joint_trapezoid_worked_example():
    # 2 rad at v = 1 rad/s, a = 2 rad/s^2: accelerate 0.5 s, cruise 1.5 s, brake 0.5 s -> 2.5 s.
    trajectory = time_optimal([[0.0], [2.0]], [1.0], [2.0], control_rate_hz=1000.0)
    assert 2.5 <= trajectory.duration <= 2.5 * 1.005 + 1e-3
    # Cruising at the limit, less the slow-down that rounds 2.5 s up to whole periods (<= 1 ms).
    assert trajectory.qd[trajectory.t.size // 2, 0] == pytest.approx(1.0 / (1.0 + 1e-3 / 2.5), rel=1e-4)


def test_straight_diagonal_is_limited_by_the_most_constrained_joint():
    # Direction (0.6, 0.8), length 5: path speed <= min(1/0.6, 1/0.8) = 1.25, path acceleration
    # <= min(1/0.6, 2/0.8) = 5/3 -> 5/1.25 + 1.25/(5/3) = 4.75 s; joint 2 reaches its limit.
    trajectory = time_optimal([[0.0, 0.0], [3.0, 4.0]], [1.0, 1.0], [1.0, 2.0])
    assert 4.75 <= trajectory.duration <= 4.75 * 1.005 + 1e-3
    cruise = trajectory.qd[trajectory.t.size // 2]
    np.testing.assert_allclose(cruise, [0.75, 1.0], rtol=1e-3 / 4.75)
    assert polyline_distance(trajectory.q, np.array([[0.0, 0.0], [3.0, 4.0]])).max() < 1e-12


@pytest.mark.parametrize(("seed", "count", "max_deviation"), [(0, 2, 0.01), (1, 5, 0.01), (2, 12, 0.05),
                                                              (3, 25, 0.002), (4, 30, 0.02)])
def test_random_paths_respect_limits_endpoints_and_deviation(seed, count, max_deviation):
    waypoints = random_path(np.random.default_rng(seed), count)
    trajectory = time_optimal(waypoints, PANDA_VEL, PANDA_ACC, control_rate_hz=500.0,
                              max_deviation=max_deviation, label="transit")
    assert check_limits(trajectory, PANDA_VEL, PANDA_ACC) <= 1.0 + SLACK
    np.testing.assert_array_equal(trajectory.q[[0, -1]], waypoints[[0, -1]])
    np.testing.assert_array_equal(trajectory.qd[[0, -1]], 0.0)
    np.testing.assert_allclose(np.diff(trajectory.t), 1.0 / 500.0, rtol=1e-9)
    assert trajectory.max_deviation <= max_deviation * (1 + 1e-12)
    assert polyline_distance(trajectory.q, waypoints).max() <= trajectory.max_deviation + 1e-12
    assert trajectory.segments[0].label == "transit"


def test_long_path_saturates_a_limit():
    waypoints = random_path(np.random.default_rng(7), 25)
    ratios = limit_ratios(time_optimal(waypoints, PANDA_VEL, PANDA_ACC), PANDA_VEL, PANDA_ACC)
    assert max(ratios.velocity, ratios.acceleration) >= 0.99
    assert ratios.acceleration >= 0.95  # every rest-to-rest start accelerates at a limit


def test_samples_agree_with_toppra_constant_acceleration_parametrizer():
    waypoints = random_path(np.random.default_rng(8), 8)
    waypoints -= waypoints[0]  # _sample takes the path relative to its first waypoint
    path = BlendedPath(waypoints, 0.01)
    profile = _optimal_profile(path, PANDA_VEL, PANDA_ACC, 100)
    times = np.linspace(0.0, profile.duration, 777)
    ours = _sample(path, profile, times, 1.0, path.waypoints, 1.0, "motion")
    reference = ParametrizeConstAccel(path, profile.s, profile.sd)
    assert reference.duration == pytest.approx(profile.duration, rel=1e-12)
    inner = slice(1, -1)  # the end samples are pinned to the exact waypoints / rest
    np.testing.assert_allclose(ours.q[inner], reference(times[inner], 0), atol=1e-9)
    np.testing.assert_allclose(ours.qd[inner], reference(times[inner], 1), atol=1e-9)
    np.testing.assert_allclose(ours.qdd[inner], reference(times[inner], 2), atol=1e-7)


def test_velocities_and_accelerations_are_derivatives_of_the_samples():
    waypoints = random_path(np.random.default_rng(9), 10)
    trajectory = time_optimal(waypoints, PANDA_VEL, PANDA_ACC, control_rate_hz=2000.0)
    h = np.diff(trajectory.t)[:, None]
    # Trapezoid rule on each step: exact to O(h^3) where the motion is smooth. The path
    # acceleration switches at toppra's gridpoints, so a few percent of steps straddle a jump.
    velocity_error = np.abs(np.diff(trajectory.q, axis=0) / h - 0.5 * (trajectory.qd[1:] + trajectory.qd[:-1]))
    acceleration_error = np.abs(np.diff(trajectory.qd, axis=0) / h - 0.5 * (trajectory.qdd[1:] + trajectory.qdd[:-1]))
    assert np.mean(velocity_error.max(axis=1) < 1e-9) > 0.97
    assert np.mean(acceleration_error.max(axis=1) < 1e-8) > 0.97
    assert velocity_error.max() < 0.5 * h[0, 0] * 2 * PANDA_ACC.max()
    assert acceleration_error.max() < 2 * PANDA_ACC.max()


def test_zero_length_paths_give_one_sample_at_rest():
    for waypoints in ([[0.1, 0.2]], [[0.1, 0.2], [0.1, 0.2]], [[0.1, 0.2]] * 3):
        trajectory = time_optimal(waypoints, [1.0, 1.0], [1.0, 1.0], label="close")
        assert trajectory.t.tolist() == [0.0]
        np.testing.assert_array_equal(trajectory.q, [[0.1, 0.2]])
        assert trajectory.segments[0].label == "close"


def test_consecutive_duplicates_do_not_change_the_motion():
    waypoints = random_path(np.random.default_rng(10), 4)
    plain = time_optimal(waypoints, PANDA_VEL, PANDA_ACC)
    doubled = time_optimal(np.repeat(waypoints, 2, axis=0), PANDA_VEL, PANDA_ACC)
    np.testing.assert_array_equal(doubled.t, plain.t)
    np.testing.assert_allclose(doubled.q, plain.q, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"waypoints": [[0.0, np.nan], [1.0, 1.0]]}, "waypoints"),
        ({"waypoints": [0.0, 1.0]}, "waypoints"),
        ({"waypoints": np.zeros((0, 2))}, "waypoints"),
        ({"velocity_limits": [1.0, 0.0]}, "velocity_limits"),
        ({"velocity_limits": [1.0, 1.0, 1.0]}, "velocity_limits"),
        ({"acceleration_limits": [1.0, -2.0]}, "acceleration_limits"),
        ({"acceleration_limits": [1.0, np.inf]}, "acceleration_limits"),
        ({"control_rate_hz": 0.0}, "control_rate_hz"),
        ({"control_rate_hz": "fast"}, "control_rate_hz"),
        ({"max_deviation": -0.1}, "max_deviation"),
        ({"grid_intervals": 0}, "grid_intervals"),
    ],
)
def test_bad_input_names_the_argument(kwargs, field):
    arguments = {"waypoints": [[0.0, 0.0], [1.0, 1.0]], "velocity_limits": [1.0, 1.0],
                 "acceleration_limits": [1.0, 1.0]}
    options = {k: kwargs.pop(k) for k in list(kwargs) if k not in arguments}
    arguments.update(kwargs)
    with pytest.raises(InputError) as info:
        time_optimal(**arguments, **options)
    assert info.value.field == field
    assert str(info.value).startswith(f"time_optimal: {field}: ")


@pytest.mark.parametrize("waypoints", [
    np.linspace([0.0, 0.0], [1.0, 2.0], 20),  # collinear: blends of half a segment meet exactly
    np.array([[0.01 * i, 0.01 * (i % 2)] for i in range(30)]),  # short zigzag, every blend maximal
    np.array([[0.0, 0.0], [1.0, 1.0], [0.2, 0.2], [1.0, 0.0]]),  # reversal on the line
])
def test_degenerate_corners_are_timed_within_limits(waypoints):
    trajectory = time_optimal(waypoints, [1.0, 1.0], [2.0, 2.0], control_rate_hz=200.0)
    assert check_limits(trajectory, [1.0, 1.0], [2.0, 2.0]) <= 1.0 + SLACK
    assert polyline_distance(trajectory.q, waypoints).max() <= trajectory.max_deviation + 1e-12
    np.testing.assert_array_equal(trajectory.q[[0, -1]], waypoints[[0, -1]])


def test_tiny_deviation_stops_at_the_corner():
    # Blends of 4e-13 rad: the motion all but stops at the corner, two 1 rad legs of 2 s each.
    trajectory = time_optimal([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], [1.0, 1.0], [1.0, 1.0], max_deviation=1e-13)
    assert 4.0 <= trajectory.duration <= 4.0 * 1.005 + 1e-3


def test_motion_stays_within_the_waypoints_joint_range():
    # Corners pressed against joint limits: blends cut inside, never beyond a limit the waypoints respect.
    rng = np.random.default_rng(12)
    waypoints = np.clip(random_path(rng, 20, step=0.6), -1.0, 1.0)
    trajectory = time_optimal(waypoints, PANDA_VEL, PANDA_ACC, max_deviation=0.05)
    assert np.all(trajectory.q >= waypoints.min(axis=0) - 1e-12)
    assert np.all(trajectory.q <= waypoints.max(axis=0) + 1e-12)


@pytest.mark.parametrize(("velocity_constraint", "holds"), [(IntervalVelocityConstraint, True),
                                                            (JointVelocityConstraint, False)])
def test_velocity_limit_holds_between_gridpoints_through_a_reversal(velocity_constraint, holds):
    # One joint reversing twice: on each blend the tangent falls to zero at the middle gridpoint,
    # where toppra's plain constraint then allows any speed, and the joint overshoots its limit
    # between gridpoints. The interval constraint bounds each gridpoint by its neighbours' tangents.
    path = BlendedPath(np.array([[0.0], [1.0], [0.2], [1.0]]), max_deviation=0.05)
    gridpoints = path.gridpoints(100)
    constraints = [velocity_constraint(np.array([1.0])), JointAccelerationConstraint(np.array([200.0]))]
    _, sd, _ = TOPPRA(constraints, path, gridpoints=gridpoints, solver_wrapper="seidel").compute_parameterization(0, 0)
    profile = PathVelocityProfile.from_velocities(gridpoints, np.maximum(sd, 0.0))
    dense = _sample(path, profile, np.linspace(0.0, profile.duration, 20001), 1.0, path.waypoints, 1.0,
                    "motion")
    velocity = limit_ratios(dense, [1.0], [200.0]).velocity
    assert (velocity <= 1.0 + 1e-9) if holds else (velocity > 1.01)


@pytest.mark.parametrize("seed", [0, 5])
def test_duration_agrees_with_toppra_on_a_fine_uniform_grid(seed):
    # The same path timed by plain toppra on 3000 equal steps: within a percent of our ~150 points.
    waypoints = random_path(np.random.default_rng(seed), 15)
    path = BlendedPath(waypoints, 0.01)
    gridpoints = np.linspace(*path.path_interval, 3001)
    constraints = [JointVelocityConstraint(PANDA_VEL), JointAccelerationConstraint(PANDA_ACC)]
    _, sd, _ = TOPPRA(constraints, path, gridpoints=gridpoints, solver_wrapper="seidel").compute_parameterization(0, 0)
    fine = PathVelocityProfile.from_velocities(gridpoints, np.maximum(sd, 0.0)).duration
    ours = time_optimal(waypoints, PANDA_VEL, PANDA_ACC, max_deviation=0.01).duration
    assert ours == pytest.approx(fine, rel=0.01)


@pytest.mark.parametrize("factor", [1e-6, 1e-3, 1e3])
def test_timing_is_covariant_under_scaling_path_and_limits_together(factor):
    # Scaling positions and the velocity and acceleration limits by the same factor leaves the
    # times unchanged; tiny paths (toppra's own tolerances are absolute) must work too.
    waypoints = random_path(np.random.default_rng(13), 6)
    reference = time_optimal(waypoints, PANDA_VEL, PANDA_ACC, control_rate_hz=1000.0)
    scaled = time_optimal(factor * waypoints, factor * PANDA_VEL, factor * PANDA_ACC, control_rate_hz=1000.0,
                          max_deviation=factor * 0.01)
    assert scaled.duration == pytest.approx(reference.duration, abs=1e-3 + 1e-9)
    assert check_limits(scaled, factor * PANDA_VEL, factor * PANDA_ACC) <= 1.0 + SLACK
    np.testing.assert_array_equal(scaled.q[[0, -1]], factor * waypoints[[0, -1]])
    assert scaled.max_deviation == pytest.approx(factor * reference.max_deviation, rel=1e-9)
