import numpy as np
import pytest

from graspplan.errors import ContactError
from graspplan.grasp import Contact, check_contacts, tangent_bases


def test_normal_is_normalised_and_arrays_are_read_only():
    contact = Contact(position=[0, 0, 0.05], normal=[0, 0, -3], model="point_friction", friction=0.5)
    np.testing.assert_allclose(contact.normal, [0, 0, -1])
    assert contact.components == 3 and contact.dimension == 3
    with pytest.raises(ValueError):
        contact.position[0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        (dict(normal=[0, 0, 0]), r"^normal: must be a non-zero finite 3-vector"),
        (dict(normal=[0, np.nan, 1]), r"^normal: must be a non-zero finite 3-vector"),
        (dict(normal=[0, np.inf, 1]), r"^normal: must be a non-zero finite 3-vector"),
        (dict(normal=[1, 0]), r"^normal: must be a non-zero finite 3-vector"),
        (dict(position=[0, np.nan, 0]), r"^position: must be a finite 2- or 3-vector"),
        (dict(position=[1, 2, 3, 4]), r"^position: must be a finite 2- or 3-vector"),
        (dict(position="abc"), r"^position: must be a finite 2- or 3-vector"),
        (dict(friction=-0.1), r"^friction: must be a finite number >= 0"),
        (dict(friction=np.nan), r"^friction: must be a finite number >= 0"),
        (dict(friction="high"), r"^friction: must be a number >= 0"),
        (dict(model="sticky"), r"^model: unknown model 'sticky'; expected one of frictionless, point_friction"),
        (dict(model="soft_finger", torsional_friction=-1.0), r"^torsional_friction: must be a finite number"),
    ],
)
def test_invalid_contact_names_the_field(kwargs, pattern):
    arguments = dict(position=[0.05, 0, 0], normal=[-1, 0, 0], model="point_friction", friction=0.5)
    arguments.update(kwargs)
    with pytest.raises(ContactError, match=pattern):
        Contact(**arguments)


def test_models_ignore_coefficients_they_cannot_use():
    frictionless = Contact(position=[0, 0, 1], normal=[0, 0, -1], model="frictionless", friction=0.5,
                           torsional_friction=0.01)
    hard = Contact(position=[0, 0, 1], normal=[0, 0, -1], model="point_friction", friction=0.5,
                   torsional_friction=0.01)
    assert (frictionless.friction, frictionless.torsional_friction) == (0.0, 0.0)
    assert (hard.friction, hard.torsional_friction) == (0.5, 0.0)


def test_soft_finger_needs_3d():
    with pytest.raises(ContactError, match=r"^model: soft_finger needs a 3D contact"):
        Contact(position=[0.05, 0], normal=[-1, 0], model="soft_finger", friction=0.5)


def test_check_contacts_names_the_index():
    planar = Contact(position=[0.05, 0], normal=[-1, 0], model="point_friction", friction=0.5)
    spatial = Contact(position=[0.05, 0, 0], normal=[-1, 0, 0], model="point_friction", friction=0.5)
    with pytest.raises(ContactError, match=r"^contacts: at least one contact is needed"):
        check_contacts([])
    with pytest.raises(ContactError, match=r"^contacts\[2\]\.position: is 3D but contacts\[0\] is 2D"):
        check_contacts([planar, planar, spatial])
    with pytest.raises(ContactError, match=r"^contacts\[1\]: expected a Contact, got dict"):
        check_contacts([planar, {"position": [0, 0]}])
    assert check_contacts([planar, planar]) == (planar, planar)


def test_tangent_bases_are_orthonormal_right_handed_and_deterministic():
    rng = np.random.default_rng(0)
    normals = rng.normal(size=(200, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[:3] = np.eye(3)  # axis-aligned normals are the tie-breaking cases
    tangents = tangent_bases(normals)
    frames = np.stack([normals, tangents[:, 0], tangents[:, 1]], axis=2)  # columns (n, t1, t2)
    np.testing.assert_allclose(np.einsum("kij,kil->kjl", frames, frames), np.broadcast_to(np.eye(3), (200, 3, 3)),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(frames), 1.0, atol=1e-12)
    np.testing.assert_array_equal(tangent_bases(normals[::-1])[::-1], tangents)
    # the normal (0, 0, 1) takes the x axis as first tangent
    np.testing.assert_allclose(tangents[2], [[1, 0, 0], [0, 1, 0]])


def test_planar_tangent_is_normal_turned_left():
    np.testing.assert_allclose(tangent_bases(np.array([[1.0, 0.0], [0.0, 1.0]])), [[[0, 1]], [[-1, 0]]])
