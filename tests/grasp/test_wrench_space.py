import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasp import Contact, component_slices, grasp_matrix, primitive_wrench_groups, primitive_wrenches
from graspplan.grasp.wrench_space import cone_edge_forces

from .builders import pair_3d, planar_pair, sphere_grasp


@pytest.mark.parametrize("mu", [0.1, 0.5, 1.0, 2.0])
@pytest.mark.parametrize("edges", [3, 8, 16])
def test_cone_edges_have_half_angle_atan_mu_and_are_evenly_spaced(mu, edges):
    rng = np.random.default_rng(4)
    contacts = sphere_grasp(rng, 5, mu=mu)
    forces = cone_edge_forces(contacts, edges)
    for contact, contact_forces in zip(contacts, forces):
        normal_part = contact_forces @ contact.normal
        np.testing.assert_allclose(normal_part, 1.0, atol=1e-12)
        angles = np.arccos(normal_part / np.linalg.norm(contact_forces, axis=1))
        np.testing.assert_allclose(angles, np.arctan(mu), atol=1e-12)
        tangential = contact_forces - np.outer(normal_part, contact.normal)
        consecutive = np.einsum("ij,ij->i", tangential, np.roll(tangential, -1, axis=0)) / mu**2
        np.testing.assert_allclose(consecutive, np.cos(2 * np.pi / edges), atol=1e-12)


def test_planar_cone_is_exact_two_edges():
    groups = primitive_wrench_groups(planar_pair(mu=0.3), cone_edges=8)
    # finger at (0.05, 0) pushing -x; t = (0, -1); moments / 0.05
    np.testing.assert_allclose(groups[0], [[-1, -0.3, -0.3], [-1, 0.3, 0.3]], atol=1e-15)


def test_primitive_counts_per_model():
    contacts = pair_3d("soft_finger", "frictionless") + [
        Contact(position=[0, 0.05, 0], normal=[0, -1, 0], model="point_friction", friction=0.0),
        Contact(position=[0, -0.05, 0], normal=[0, 1, 0], model="point_friction", friction=0.4),
    ]
    assert [len(g) for g in primitive_wrench_groups(contacts, cone_edges=6)] == [12, 1, 1, 6]


def test_primitive_wrenches_are_grasp_matrix_times_local_edge_forces():
    rng = np.random.default_rng(5)
    contacts = sphere_grasp(rng, 3, mu=0.7) + pair_3d("soft_finger", "soft_finger", mu=0.3, gamma=0.02)
    G = grasp_matrix(contacts)
    groups = primitive_wrench_groups(contacts, cone_edges=5)
    angles = 2 * np.pi * np.arange(5) / 5
    for contact, part, group in zip(contacts, component_slices(contacts), groups):
        mu = contact.friction
        local = np.column_stack([np.ones(5), mu * np.cos(angles), mu * np.sin(angles)])
        if contact.model == "soft_finger":
            gamma = contact.torsional_friction
            local = np.vstack([np.column_stack([local, np.full(5, gamma)]),
                               np.column_stack([local, np.full(5, -gamma)])])
        np.testing.assert_allclose(group, local @ G[:, part].T, atol=1e-13)
    assert primitive_wrenches(contacts, cone_edges=5).shape == (3 * 5 + 2 * 10, 6)


@pytest.mark.parametrize("bad", [2, 0, 2.5, True, "8"])
def test_cone_edges_must_be_an_integer_of_at_least_3(bad):
    with pytest.raises(InputError, match=r"^cone_edges: must be an integer >= 3"):
        primitive_wrenches(pair_3d("point_friction", "point_friction"), cone_edges=bad)
