import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasp import Contact, grasp_forces, grasp_matrix

from .builders import pair_3d, planar_pair, sphere_grasp, with_friction


@pytest.mark.parametrize("mu", [0.25, 0.5, 1.0])
def test_planar_weight_needs_five_over_two_mu_per_finger(mu):
    result = grasp_forces(planar_pair(mu=mu), external_wrench=[0, -5, 0])
    assert result.feasible
    assert result.max_normal_force == pytest.approx(5 / (2 * mu), rel=1e-9)
    G = grasp_matrix(planar_pair(mu=mu))
    np.testing.assert_allclose(G @ np.concatenate(result.forces) + [0, -5, 0], 0.0, atol=1e-9)
    for f_n, f_t in result.forces:
        assert f_n == pytest.approx(5 / (2 * mu), rel=1e-9) and abs(f_t) == pytest.approx(2.5, rel=1e-9)


def test_free_floating_object_gets_purely_internal_non_zero_forces():
    result = grasp_forces(planar_pair(), external_wrench=[0, 0, 0], min_normal_force=1.0)
    assert result.feasible and result.max_normal_force == pytest.approx(1.0)
    forces = np.concatenate(result.forces)
    np.testing.assert_allclose(grasp_matrix(planar_pair()) @ forces, 0.0, atol=1e-9)
    assert np.all(forces[[0, 2]] >= 1.0 - 1e-9)


def test_frictionless_fingers_cannot_hold_a_sideways_weight():
    result = grasp_forces(pair_3d("frictionless", "frictionless"), external_wrench=[0, 0, -4.9, 0, 0, 0])
    assert not result.feasible and np.isnan(result.max_normal_force) and result.forces == ()
    assert result.to_dict() == {"feasible": False, "forces": None, "max_normal_force": None}


def test_three_fingers_on_a_sphere_hold_the_weight():
    angles = 2 * np.pi * np.arange(3) / 3
    points = [0.05 * np.array([np.cos(a), np.sin(a), 0.0]) for a in angles]
    contacts = [Contact(position=p, normal=-p, model="point_friction", friction=0.5) for p in points]
    result = grasp_forces(contacts, external_wrench=[0, 0, -4.905, 0, 0, 0])
    # each finger carries a third of the weight tangentially: f_n = 4.905 / (3 mu)
    assert result.max_normal_force == pytest.approx(4.905 / 1.5, rel=1e-9)


def test_inscribed_cone_forces_satisfy_the_true_cone_and_balance():
    rng = np.random.default_rng(19)
    solved = 0
    for _ in range(20):
        contacts = sphere_grasp(rng, 4, mu=0.6) + pair_3d("soft_finger", "soft_finger", mu=0.4, gamma=0.01)
        wrench = np.concatenate([rng.normal(size=3), 0.01 * rng.normal(size=3)])
        coarse = grasp_forces(contacts, external_wrench=wrench, min_normal_force=0.2, cone_edges=8)
        if not coarse.feasible:
            continue
        solved += 1
        G = grasp_matrix(contacts, torque_scale=1.0)
        forces = np.concatenate(coarse.forces)
        np.testing.assert_allclose(G @ forces, -wrench, atol=1e-8)  # unit torque scale: physical units
        for contact, force in zip(contacts, coarse.forces):
            assert force[0] >= 0.2 - 1e-9
            assert np.linalg.norm(force[1:3]) <= contact.friction * force[0] + 1e-9
            if contact.model == "soft_finger":
                assert abs(force[3]) <= contact.torsional_friction * force[0] + 1e-9
        # the 8-edge cone lies between the true cones of mu cos(pi/8) and mu, and these between
        # the inscribed 64-edge cone of mu cos(pi/8) and the circumscribed one of mu
        inner = grasp_forces(with_friction(contacts, [c.friction * np.cos(np.pi / 8) for c in contacts]), external_wrench=wrench,
                             min_normal_force=0.2, cone_edges=64)
        outer = grasp_forces(with_friction(contacts, [c.friction / np.cos(np.pi / 64) for c in contacts]), external_wrench=wrench,
                             min_normal_force=0.2, cone_edges=64)
        assert outer.max_normal_force - 1e-9 <= coarse.max_normal_force <= inner.max_normal_force + 1e-9
    assert solved >= 10


def test_torque_scale_does_not_change_physical_forces():
    contacts = pair_3d("soft_finger", "soft_finger")
    wrench = [0.3, 0.0, -4.9, 0.01, 0.002, 0.0]
    a = grasp_forces(contacts, external_wrench=wrench, torque_scale=0.05)
    b = grasp_forces(contacts, external_wrench=wrench, torque_scale=2.0)
    assert a.max_normal_force == pytest.approx(b.max_normal_force, rel=1e-7)


@pytest.mark.parametrize("bad", [-1.0, np.nan, "lots"])
def test_min_normal_force_is_checked(bad):
    with pytest.raises(InputError, match=r"^min_normal_force: must be"):
        grasp_forces(planar_pair(), external_wrench=[0, 0, 0], min_normal_force=bad)
