import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.robot.geometry import primitive_mesh
from graspplan.scene.broad_phase import exact_shapes, extent, segment_distance
from graspplan.scene.shapes import point_segment_distance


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


def _on_segment(p, a, b):
    return point_segment_distance(p[None], a, b)[0] <= 1e-12


def test_segment_distance_matches_brute_force_and_returns_its_closest_points():
    rng = np.random.default_rng(0)
    for a0, a1, b0, b1 in _cases(rng):
        got, p, q = segment_distance(a0, a1, b0, b1)
        expected = _brute_force(a0, a1, b0, b1)
        assert got <= expected + 1e-12  # never more than a sampled pair's distance
        assert expected - got <= np.linalg.norm(a1 - a0) / 1500 + 1e-12  # sampling step bounds the gap
        assert np.linalg.norm(p - q) == pytest.approx(got, abs=1e-12)
        assert _on_segment(p, a0, a1) and _on_segment(q, b0, b1)


def test_crossing_segments_worked_example():
    d, p, q = segment_distance(
        np.array([-1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, -1.0, 0.5]), np.array([0.0, 1.0, 0.5])
    )
    assert d == pytest.approx(0.5, abs=1e-15)
    np.testing.assert_allclose(p, [0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(q, [0.0, 0.0, 0.5], atol=1e-15)


def _pose(R, t):
    """A stack of one (4, 4) pose, as the kernels take them."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T[None]


def _fine_mesh(kind, params):
    """A fine tessellation whose vertices lie on the primitive's surface."""
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=5, radius=params[0])
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=params[0], height=params[1], sections=720)
    if kind == "capsule":
        return trimesh.creation.capsule(height=params[1], radius=params[0], count=[256, 256])
    return primitive_mesh(kind, params)


@pytest.mark.parametrize(
    "kind, params",
    [("box", (0.3, 0.1, 0.05)), ("sphere", (0.07,)), ("cylinder", (0.04, 0.2)), ("capsule", (0.02, 0.15))],
)
def test_primitive_extent_is_that_of_its_surface(kind, params):
    """The closed-form extent of a primitive along an axis is that of its surface: it contains every
    surface point's projection (the separating-axis test stays conservative), and exceeds the
    finest mesh's by no more than the tessellation's error."""
    table = exact_shapes([kind], [params], [np.zeros((0, 3))])
    vertices = _fine_mesh(kind, params).vertices
    rng = np.random.default_rng(4)
    for _ in range(50):
        R = Rotation.random(random_state=rng).as_matrix()
        t = rng.normal(size=3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        lo, hi = extent(*table, 0, _pose(R, t), 0, *n)
        projected = (vertices @ R.T + t) @ n
        assert lo <= projected.min() + 1e-12 and projected.max() <= hi + 1e-12
        assert projected.min() - lo <= 5e-4 * max(params) and hi - projected.max() <= 5e-4 * max(params)


def test_hull_extent_is_that_of_its_vertices():
    rng = np.random.default_rng(5)
    vertices = rng.normal(size=(40, 3))
    table = exact_shapes(["convex"], [()], [vertices])
    for _ in range(20):
        R = Rotation.random(random_state=rng).as_matrix()
        t = rng.normal(size=3)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        projected = (vertices @ R.T + t) @ n
        assert extent(*table, 0, _pose(R, t), 0, *n) == pytest.approx((projected.min(), projected.max()), abs=1e-12)
