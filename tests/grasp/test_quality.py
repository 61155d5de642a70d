import numpy as np
import pytest
from scipy.spatial import ConvexHull

from graspplan.grasp import (
    epsilon_l1, grasp_matrix, is_force_closure, primitive_wrenches,
    singular_value_measures, volume_l1,
)
from graspplan.grasp.quality import wrench_hull

from .builders import (
    brute_force_epsilon, moved, pair_3d, planar_grasp, planar_pair, random_rotation, sphere_grasp, with_friction,
)


def test_planar_epsilon_matches_direct_hull_enumeration():
    rng = np.random.default_rng(11)
    positive = 0
    for count in (2, 3, 4):
        for _ in range(25):
            wrenches = primitive_wrenches(planar_grasp(rng, count, mu=rng.uniform(0.05, 0.8)))
            expected = brute_force_epsilon(wrenches)
            assert epsilon_l1(wrenches) == pytest.approx(expected, abs=1e-9)
            positive += expected > 0
    assert positive > 10


def test_planar_pair_values():
    wrenches = primitive_wrenches(planar_pair(mu=0.5))
    # the four primitives form a tetrahedron: its volume is |det| / 6
    edges = wrenches[1:] - wrenches[0]
    assert volume_l1(wrenches) == pytest.approx(abs(np.linalg.det(edges)) / 6, rel=1e-12)
    assert epsilon_l1(wrenches) == pytest.approx(brute_force_epsilon(wrenches), abs=1e-12)
    smallest, isotropy = singular_value_measures(grasp_matrix(planar_pair()))
    # G G^T = 2 I for the symmetric squeeze
    assert smallest == pytest.approx(np.sqrt(2)) and isotropy == pytest.approx(1.0)


def test_fast_hull_agrees_with_default_qhull_options():
    rng = np.random.default_rng(12)
    for count in (3, 4, 5):
        for _ in range(10):
            wrenches = primitive_wrenches(sphere_grasp(rng, count, mu=0.6), cone_edges=8)
            reference = ConvexHull(wrenches)
            hull = wrench_hull(wrenches)
            assert hull.volume == pytest.approx(reference.volume, rel=1e-9)
            assert np.max(hull.equations[:, -1]) == pytest.approx(np.max(reference.equations[:, -1]), abs=1e-12)


def test_degenerate_wrench_sets_give_zero_not_an_error():
    flat = primitive_wrenches(pair_3d("point_friction", "point_friction"))
    assert epsilon_l1(flat) == 0.0 and volume_l1(flat) == 0.0
    single = primitive_wrenches(pair_3d("frictionless", "frictionless")[:1])
    assert epsilon_l1(single) == 0.0
    assert epsilon_l1(np.ones((20, 6))) == 0.0


def test_epsilon_positive_exactly_in_force_closure():
    rng = np.random.default_rng(13)
    verdicts = []
    for count in (2, 3, 4):
        for _ in range(40):
            wrenches = primitive_wrenches(sphere_grasp(rng, count, mu=rng.uniform(0.05, 0.8)))
            closure = is_force_closure(wrenches)
            assert (epsilon_l1(wrenches) > 0) == closure
            assert (volume_l1(wrenches) > 0) == closure
            verdicts.append(closure)
    assert any(verdicts) and not all(verdicts)


def test_epsilon_unchanged_by_scaling_object_with_torque_scale():
    rng = np.random.default_rng(14)
    for _ in range(10):
        contacts = sphere_grasp(rng, 4, mu=0.5)
        com = rng.normal(size=3) * 0.005
        base = epsilon_l1(primitive_wrenches(contacts, center_of_mass=com, torque_scale=0.05))
        for scale in (0.1, 3.0, 40.0):
            scaled = moved(contacts, np.eye(3), np.zeros(3), scale=scale)
            value = epsilon_l1(primitive_wrenches(scaled, center_of_mass=scale * com, torque_scale=0.05 * scale))
            assert value == pytest.approx(base, abs=1e-12)


def test_planar_epsilon_unchanged_by_rigid_transform():
    rng = np.random.default_rng(15)
    for _ in range(20):
        contacts = planar_grasp(rng, 3, mu=0.5)
        R, t = random_rotation(rng, 2), rng.normal(size=2)
        before = epsilon_l1(primitive_wrenches(contacts, torque_scale=0.05))
        after = epsilon_l1(primitive_wrenches(moved(contacts, R, t), center_of_mass=t, torque_scale=0.05))
        assert after == pytest.approx(before, abs=1e-12)


def test_spatial_epsilon_under_rigid_transform_stays_within_cone_discretisation_bounds():
    """Rotating the grasp turns each 8-edge cone about its normal. Whatever the turn, that cone lies
    between the cones of friction mu cos(pi/8) and mu, and those are bracketed by 16-edge cones:
    the inscribed one of mu cos(pi/8) and the circumscribed one of mu (friction mu / cos(pi/16))."""
    rng = np.random.default_rng(16)
    mu = 0.8
    checked = 0
    while checked < 4:
        contacts = sphere_grasp(rng, 4, mu=mu)
        lower = epsilon_l1(primitive_wrenches(with_friction(contacts, mu * np.cos(np.pi / 8)), cone_edges=16))
        if lower == 0.0:
            continue
        upper = epsilon_l1(primitive_wrenches(with_friction(contacts, mu / np.cos(np.pi / 16)), cone_edges=16))
        R, t = random_rotation(rng, 3), rng.normal(size=3)
        before = epsilon_l1(primitive_wrenches(contacts, torque_scale=0.05))
        after = epsilon_l1(primitive_wrenches(moved(contacts, R, t), center_of_mass=t, torque_scale=0.05))
        for value in (before, after):
            assert lower - 1e-12 <= value <= upper + 1e-12
        checked += 1


def test_epsilon_non_decreasing_in_friction():
    rng = np.random.default_rng(17)
    for _ in range(15):
        contacts = sphere_grasp(rng, 3, mu=0.0)
        values = [epsilon_l1(primitive_wrenches(with_friction(contacts, mu))) for mu in np.linspace(0, 1.2, 7)]
        assert all(b >= a - 1e-12 for a, b in zip(values, values[1:]))
    planar = planar_pair()
    values = [epsilon_l1(primitive_wrenches(with_friction(planar, mu))) for mu in np.linspace(0, 2, 9)]
    assert all(b >= a - 1e-12 for a, b in zip(values, values[1:])) and values[-1] > values[1] > 0
