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
