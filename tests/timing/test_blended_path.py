import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.timing import BlendedPath, polyline_distance

from .common import random_path


def test_right_angle_corner_worked_example():
    # Unit legs along x then y; deviation 0.01 needs a blend of l = 4 * 0.01 / sin(90 deg) = 0.04.
    waypoints = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    path = BlendedPath(waypoints, max_deviation=0.01)
    np.testing.assert_allclose(path.breakpoints, [0.0, 0.96, 1.04, 2.0])
    middle = path(np.array([1.0]))[0]
    np.testing.assert_allclose(middle, [1.0 - 0.01, 0.01])  # corner + l (u_out - u_in) / 4
    assert path.deviation_bound == pytest.approx(0.01)
    assert polyline_distance(middle[None, :], waypoints)[0] == pytest.approx(0.01)


def test_path_is_c1_and_ends_at_the_waypoints(rng):
    waypoints = random_path(rng, 12)
    path = BlendedPath(waypoints, max_deviation=0.02)
    inner = path.breakpoints[1:-1]
    h = 1e-9
    for order in (0, 1):
        np.testing.assert_allclose(path(inner - h, order), path(inner + h, order), atol=1e-7)
    np.testing.assert_allclose(path(path.path_interval), waypoints[[0, -1]], atol=1e-14)
    # Straight pieces have unit speed in s; the first and last pieces are straight.
    np.testing.assert_allclose(np.linalg.norm(path(np.array([0.0, path.path_interval[1]]), 1), axis=1), 1.0)


def test_dense_samples_stay_within_the_bound_which_is_nearly_attained(rng):
    for max_deviation in (0.005, 0.05):
        waypoints = random_path(rng, 15)
        path = BlendedPath(waypoints, max_deviation)
        s = np.linspace(*path.path_interval, 20001)
        distance = polyline_distance(path(s), waypoints)
        assert path.deviation_bound <= max_deviation * (1 + 1e-12)
        assert distance.max() <= path.deviation_bound + 1e-12
        assert distance.max() >= 0.99 * path.deviation_bound


def test_reversal_stays_on_the_line():
    waypoints = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])
    path = BlendedPath(waypoints, max_deviation=0.1)
    s = np.linspace(*path.path_interval, 1001)
    assert polyline_distance(path(s), waypoints).max() < 1e-12
    assert path.deviation_bound < 1e-12


def test_gridpoints_straddle_each_piece_boundary(rng):
    path = BlendedPath(random_path(rng, 6), max_deviation=0.02)
    grid = path.gridpoints(50)
    assert grid[0] == 0.0 and grid[-1] == path.path_interval[1]
    assert np.all(np.diff(grid) > 0)
    for boundary in path.breakpoints[1:-1]:
        index = np.searchsorted(grid, boundary)
        assert grid[index - 1] < boundary < grid[index]
        assert grid[index] - grid[index - 1] < 1e-4 * (path.breakpoints[-1])


def test_coincident_waypoints_cannot_be_blended():
    with pytest.raises(InputError, match="waypoints: all waypoints coincide"):
        BlendedPath(np.ones((2, 3)), max_deviation=0.01)
