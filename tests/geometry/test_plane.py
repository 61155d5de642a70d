"""The support plane: heights, frames, cache keys."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.errors import InputError
from graspplan.geometry import SupportPlane


def test_height_is_the_signed_distance_above_the_plane():
    plane = SupportPlane.from_point_and_normal([0.0, 0.0, 0.2], [0.0, 0.0, 2.0])  # normalised
    assert np.allclose(plane.normal, [0, 0, 1]) and plane.offset == pytest.approx(0.2)
    assert np.allclose(plane.height([[1.0, 2.0, 0.25], [0.0, 0.0, 0.1]]), [0.05, -0.1])


def test_a_plane_moved_to_another_frame_gives_every_point_the_same_height():
    rng = np.random.default_rng(3)
    for _ in range(20):
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        T[:3, 3] = rng.normal(size=3)
        plane_a = SupportPlane.from_point_and_normal(rng.normal(size=3), rng.normal(size=3))
        p_a = rng.normal(size=(10, 3))
        p_b = p_a @ T[:3, :3].T + T[:3, 3]
        plane_b = plane_a.transformed(T)
        assert np.allclose(plane_b.height(p_b), plane_a.height(p_a))
        assert np.allclose(plane_b.transformed(np.linalg.inv(T)).key(), plane_a.key())


def test_the_key_tells_planes_apart_and_is_stable():
    a = SupportPlane([0.0, 0.0, 1.0], 0.1)
    assert a.key() == SupportPlane([0.0, 0.0, 1.0 + 1e-12], 0.1 + 1e-12).key()
    assert a.key() != SupportPlane([0.0, 0.0, 1.0], 0.101).key()
    assert a.key() != SupportPlane([0.0, 1.0, 0.0], 0.1).key()


@pytest.mark.parametrize("normal, offset", [([0, 0, 0], 0.0), ([0, 0, np.nan], 0.0), ([0, 1], 0.0),
                                            ([0, 0, 1], np.inf)])
def test_a_bad_plane_is_refused(normal, offset):
    with pytest.raises(InputError):
        SupportPlane(np.asarray(normal, float), offset)


def test_a_side_stays_in_the_plane_moves_with_it_and_is_in_the_key():
    plane = SupportPlane([0.0, 0.0, 1.0], 0.1, side=[1.0, 1.0, 0.5])  # made horizontal and unit
    assert np.allclose(plane.side, [np.sqrt(0.5), np.sqrt(0.5), 0.0])
    assert np.allclose(plane.rotation()[:, 0], plane.side) and np.allclose(plane.rotation()[:, 2], plane.normal)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_matrix()
    moved = plane.transformed(T)
    assert np.allclose(moved.side, T[:3, :3] @ plane.side) and abs(moved.side @ moved.normal) < 1e-12
    assert plane.key() != SupportPlane([0.0, 0.0, 1.0], 0.1).key()
    assert plane.key() != SupportPlane([0.0, 0.0, 1.0], 0.1, side=[1.0, 0.0, 0.0]).key()
    with pytest.raises(InputError, match="side"):
        SupportPlane([0.0, 0.0, 1.0], 0.1, side=[0.0, 0.0, 1.0])


def test_the_footprint_frame_runs_along_a_turned_box_standing_on_the_plane():
    import trimesh

    box = trimesh.creation.box(extents=(0.1, 0.04, 0.03))
    R = Rotation.from_euler("z", 0.4).as_matrix()
    p = box.vertices @ R.T
    F = SupportPlane([0.0, 0.0, 1.0], -0.015).footprint_rotation(p)
    assert np.allclose(F[:, 2], [0, 0, 1]) and np.allclose(F.T @ F, np.eye(3))
    assert abs(F[:, 0] @ R[:, 0]) == pytest.approx(1.0)  # along the box's long side
