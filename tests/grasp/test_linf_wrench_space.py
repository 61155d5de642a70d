import itertools

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from graspplan.grasp import Contact, epsilon_l1, epsilon_linf, primitive_wrench_groups
from graspplan.grasp.linf_wrench_space import face_directions

from .builders import pair_3d, planar_grasp, sphere_grasp


def brute_force_linf_epsilon(groups):
    """Hull of every sum of one choice (zero or a primitive) per contact: the Minkowski sum itself."""
    dim = groups[0].shape[1]
    options = [np.vstack([np.zeros((1, dim)), g]) for g in groups]
    points = np.array([np.sum(choice, axis=0) for choice in itertools.product(*options)])
    hull = ConvexHull(points)
    return max(0.0, -float(np.max(hull.equations[:, -1])))


def face_counts(points):
    counts = {}
    for basis in face_directions(points):
        counts[basis.shape[0]] = counts.get(basis.shape[0], 0) + 1
    return counts


def test_faces_of_a_cone_pyramid_and_a_square():
    contact = Contact(position=[0, 0, 0.05], normal=[0, 0, -1], model="point_friction", friction=0.5)
    group = primitive_wrench_groups([contact, *pair_3d("frictionless", "frictionless")], cone_edges=8)[0]
    # apex 0 over an octagon: 16 edges, 8 triangles and the octagon, the 3D pyramid itself
    assert face_counts(np.vstack([np.zeros((1, 6)), group])) == {1: 16, 2: 9, 3: 1}
    square = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [1, 1, 0, 0], [0, 1, 0, 0], [0.5, 0.5, 0, 0]])
    assert face_counts(square) == {1: 4, 2: 1}
    for basis in face_directions(np.vstack([np.zeros((1, 6)), group])):
        np.testing.assert_allclose(basis @ basis.T, np.eye(len(basis)), atol=1e-12)


def test_matches_the_full_minkowski_sum():
    rng = np.random.default_rng(18)
    for _ in range(8):
        planar = primitive_wrench_groups(planar_grasp(rng, 4, mu=0.6))
        assert epsilon_linf(planar) == pytest.approx(brute_force_linf_epsilon(planar), abs=1e-9)
    positive = 0
    for _ in range(6):
        groups = primitive_wrench_groups(sphere_grasp(rng, 3, mu=1.0), cone_edges=4)
        expected = brute_force_linf_epsilon(groups)
        assert epsilon_linf(groups) == pytest.approx(expected, abs=1e-9)
        assert expected >= epsilon_l1(np.vstack(groups))
        positive += expected > 0
    assert positive >= 2
    mixed = primitive_wrench_groups(pair_3d("soft_finger", "point_friction") + sphere_grasp(rng, 1, 0.5), cone_edges=4)
    assert epsilon_linf(mixed) == pytest.approx(brute_force_linf_epsilon(mixed), abs=1e-9)


def test_symmetric_three_finger_grasp():
    angles = 2 * np.pi * np.arange(3) / 3
    points = [0.05 * np.array([np.cos(a), np.sin(a), 0.0]) for a in angles]
    contacts = [Contact(position=p, normal=-p, model="point_friction", friction=0.5) for p in points]
    groups = primitive_wrench_groups(contacts, cone_edges=4)
    assert epsilon_linf(groups) == pytest.approx(brute_force_linf_epsilon(groups), abs=1e-9)


def test_flat_wrench_space_gives_zero():
    assert epsilon_linf(primitive_wrench_groups(pair_3d("point_friction", "point_friction"))) == 0.0
    assert epsilon_linf(primitive_wrench_groups(pair_3d("frictionless", "frictionless"))) == 0.0
