import numpy as np

from graspplan.timing.polyline import merge_duplicates, polyline_distance


def test_merge_duplicates_keeps_the_last_point_exactly():
    waypoints = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 1e-12]])
    merged = merge_duplicates(waypoints)
    np.testing.assert_array_equal(merged, [[0.0, 0.0], [1.0, 1e-12]])
    np.testing.assert_array_equal(merge_duplicates(np.zeros((3, 2))), np.zeros((1, 2)))


def test_polyline_distance_worked_example():
    waypoints = np.array([[0.0, 0.0], [1.0, 0.0]])
    q = np.array([[0.5, 1.0], [2.0, 0.0], [-3.0, 4.0]])
    np.testing.assert_allclose(polyline_distance(q, waypoints), [1.0, 1.0, 5.0])
    np.testing.assert_allclose(polyline_distance(q, waypoints[:1]), [np.hypot(0.5, 1.0), 2.0, 5.0])
