import numpy as np

from graspplan.grasp import grasp_matrix, internal_forces

from .builders import pair_3d, planar_pair, sphere_grasp


def projector(basis):
    return basis @ basis.T


def test_planar_squeeze_basis():
    result = internal_forces(grasp_matrix(planar_pair()))
    assert result.dimension == 1
    np.testing.assert_allclose(result.basis[:, 0], np.array([1, 0, 1, 0]) / np.sqrt(2), atol=1e-12)


def test_hard_and_soft_finger_squeeze_only():
    result = internal_forces(grasp_matrix(pair_3d("point_friction", "soft_finger")))
    assert result.dimension == 1
    np.testing.assert_allclose(result.basis[:, 0], np.array([1, 0, 0, 1, 0, 0, 0]) / np.sqrt(2), atol=1e-12)


def test_two_soft_fingers_squeeze_and_opposed_torsion():
    result = internal_forces(grasp_matrix(pair_3d("soft_finger", "soft_finger")))
    assert result.dimension == 2
    squeeze = np.array([1, 0, 0, 0, 1, 0, 0, 0]) / np.sqrt(2)
    torsion = np.array([0, 0, 0, 1, 0, 0, 0, 1]) / np.sqrt(2)
    np.testing.assert_allclose(projector(result.basis), projector(np.column_stack([squeeze, torsion])), atol=1e-12)


def test_general_solution_applies_the_wrench_and_spans_all_solutions():
    rng = np.random.default_rng(3)
    G = grasp_matrix(sphere_grasp(rng, 4, mu=0.5))
    result = internal_forces(G)
    assert result.dimension == 12 - 6
    np.testing.assert_allclose(result.basis.T @ result.basis, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(G @ result.basis, 0.0, atol=1e-12)
    wrench, lam = rng.normal(size=6), rng.normal(size=12)
    f = result.general_solution(wrench, lam)
    np.testing.assert_allclose(G @ f, wrench, atol=1e-12)
    # any solution f* is reached with lambda = f*: its null-space part is kept, the rest is G^+ w
    other = np.linalg.lstsq(G, wrench, rcond=None)[0] + result.basis @ rng.normal(size=6)
    np.testing.assert_allclose(result.general_solution(wrench, other), other, atol=1e-12)
    np.testing.assert_allclose(result.pseudo_inverse, np.linalg.pinv(G), atol=1e-12)
