import numpy as np

from graspplan.grasp import component_slices, grasp_matrix, tangent_bases

from .builders import moved, pair_3d, planar_pair, random_rotation, sphere_grasp


def test_planar_squeeze_grasp_matrix():
    G = grasp_matrix(planar_pair())
    # columns: finger 1 (n=-x, t=-y) at x=+0.05, finger 2 (n=+x, t=+y) at x=-0.05; moments / 0.05
    np.testing.assert_allclose(G, [[-1, 0, 1, 0], [0, -1, 0, 1], [0, -1, 0, -1]], atol=1e-15)
    assert np.linalg.matrix_rank(G) == 3


def test_hard_and_soft_finger_shape_rank_and_torsion_column():
    G = grasp_matrix(pair_3d("point_friction", "soft_finger"), torque_scale=0.05)
    assert G.shape == (6, 7)
    assert np.linalg.matrix_rank(G) == 6
    # the soft finger's torsion (last column) is a pure moment about its normal +x, divided by 0.05
    np.testing.assert_allclose(G[:, 6], [0, 0, 0, 20, 0, 0])


def local_frames(contacts):
    """Per contact the 3x3 matrix of columns (n, t1, t2)."""
    normals = np.array([c.normal for c in contacts])
    tangents = tangent_bases(normals)
    return np.stack([normals, tangents[:, 0], tangents[:, 1]], axis=2)


def test_grasp_matrix_maps_local_forces_to_net_force_and_torque():
    rng = np.random.default_rng(1)
    contacts = sphere_grasp(rng, 4, mu=0.5)
    com = np.array([0.01, -0.02, 0.005])
    G = grasp_matrix(contacts, center_of_mass=com, torque_scale=0.1)
    local = rng.normal(size=12)
    frames = local_frames(contacts)
    forces = [frames[i] @ local[3 * i:3 * i + 3] for i in range(4)]
    net_force = sum(forces)
    net_torque = sum(np.cross(c.position - com, f) for c, f in zip(contacts, forces))
    np.testing.assert_allclose(G @ local, np.concatenate([net_force, net_torque / 0.1]), atol=1e-13)


def test_rigid_transform_rotates_wrenches_and_local_tangent_coordinates():
    rng = np.random.default_rng(2)
    for _ in range(10):
        contacts = sphere_grasp(rng, 3, mu=0.5) + pair_3d("soft_finger", "frictionless")
        R, t = random_rotation(rng, 3), rng.normal(size=3)
        com = rng.normal(size=3) * 0.01
        G = grasp_matrix(contacts, center_of_mass=com, torque_scale=0.07)
        moved_contacts = moved(contacts, R, t)
        G_moved = grasp_matrix(moved_contacts, center_of_mass=R @ com + t, torque_scale=0.07)
        # local coordinates change by Q_i = E'_i^T R E_i (tangents are rebuilt from the new normal)
        Q = np.zeros((G.shape[1], G.shape[1]))
        for part, E, E_moved, c in zip(component_slices(contacts), local_frames(contacts),
                                       local_frames(moved_contacts), contacts):
            forces = slice(part.start, part.start + min(c.components, 3))
            Q[forces, forces] = (E_moved.T @ R @ E)[: forces.stop - forces.start, : forces.stop - forces.start]
            if c.model == "soft_finger":
                Q[part.stop - 1, part.stop - 1] = 1.0
        adjoint = np.kron(np.eye(2), R)
        np.testing.assert_allclose(G_moved @ Q, adjoint @ G, atol=1e-12)
