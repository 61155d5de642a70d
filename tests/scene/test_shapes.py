import numpy as np
import pytest
import trimesh

from graspplan.scene.shapes import RobotShapes, point_segment_distance, segment_distances


def _brute_force(a0, a1, b0, b1, n=1501):
    """Distance between segments by dense sampling of the first and exact projection on the second."""
    s = np.linspace(0.0, 1.0, n)
    points = a0 + s[:, None] * (a1 - a0)
    return float(np.min(point_segment_distance(points, b0, b1)))


def _cases(rng):
    for _ in range(200):
        a0, a1, b0, b1 = rng.normal(size=(4, 3))
        yield a0, a1, b0, b1
        yield a0, a1, b0, b0 + 0.7 * (a1 - a0)  # parallel
        yield a0, a0, b0, b1  # first is a point
        yield a0, a1, b0, b0  # second is a point
        yield a0, a0, b0, b0  # two points


def test_segment_distances_match_brute_force():
    rng = np.random.default_rng(0)
    cases = np.array(list(_cases(rng)))
    got = segment_distances(cases[:, 0], cases[:, 1], cases[:, 2], cases[:, 3])
    expected = np.array([_brute_force(*c) for c in cases])
    lengths = np.linalg.norm(cases[:, 1] - cases[:, 0], axis=1)
    assert np.all(got <= expected + 1e-12)  # never more than a sampled pair's distance
    assert np.all(expected - got <= lengths / 1500 + 1e-12)  # sampling step bounds the gap


def test_crossing_segments_worked_example():
    d = segment_distances(
        np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.5]), np.array([0.0, 1.0, 0.5])
    )
    assert d == pytest.approx(0.5, abs=1e-15)


@pytest.mark.parametrize("robot_name", ["panda_gripper", "panda_barrett"])
def test_bounds_enclose_every_shape(robot_name):
    from graspplan.robot import load_robot

    robot = load_robot(robot_name)
    shapes = RobotShapes.from_robot(robot)
    rng = np.random.default_rng(1)
    for i, shape in enumerate(robot.collision_shapes):
        mesh = shape.mesh
        surface, _ = trimesh.sample.sample_surface(mesh, 500, seed=rng)
        points = np.vstack([mesh.vertices, surface])
        to_capsule = point_segment_distance(points, shapes.capsule_a[i], shapes.capsule_b[i])
        assert np.all(to_capsule <= shapes.capsule_radius[i]), shape.link
        to_centre = np.linalg.norm(points - shapes.centre_shape[i], axis=1)
        assert np.all(to_centre <= shapes.radius[i]), shape.link
