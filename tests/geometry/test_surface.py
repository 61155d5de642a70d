"""Where a push meets a mesh: on a face, or on an edge or vertex (a box, whose normals are known)."""

import numpy as np
import pytest
import trimesh

from graspplan.errors import ContactError
from graspplan.geometry.surface import FEATURE_TOL_M, adjacent_face_normals, push_angles, pushes_off_edge

BOX = trimesh.creation.box(extents=(0.04, 0.06, 0.08))  # faces at x = +-0.02, y = +-0.03, z = +-0.04


def faces_at(mesh, points, tol=FEATURE_TOL_M):
    """The outward normals of the faces within ``tol`` of each point's nearest surface point."""
    closest, _, triangles = trimesh.proximity.closest_point(mesh, np.asarray(points, float).reshape(-1, 3))
    return [adjacent_face_normals(mesh, c, int(t), tol) for c, t in zip(closest, triangles)]


def push_on_surface(mesh, points, inward, tol=FEATURE_TOL_M):
    """(crease, deviation) (n,) [rad] of pushes along ``inward`` (n, 3) at ``points`` (n, 3)."""
    angles = [push_angles(n, d) for n, d in zip(faces_at(mesh, points, tol), np.asarray(inward, float).reshape(-1, 3))]
    return tuple(np.array(a, float).reshape(-1) for a in zip(*angles)) if angles else (np.zeros(0), np.zeros(0))


def test_a_face_has_one_normal_an_edge_two_a_corner_three():
    def normals(point):
        closest, _, triangle = trimesh.proximity.closest_point(BOX, np.asarray([point], float))
        unique = {tuple(np.round(n, 9)) for n in adjacent_face_normals(BOX, closest[0], int(triangle[0]))}
        return sorted(unique)

    assert normals([0.02, 0.01, 0.01]) == [(1.0, 0.0, 0.0)]
    assert normals([0.02, 0.03, 0.0]) == [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]
    assert normals([0.02, 0.03, 0.04]) == [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]


@pytest.mark.parametrize("turn_deg", [0.0, 10.0, 30.0, 45.0])
def test_a_push_on_an_edge_deviates_from_the_nearer_face_by_its_angle(turn_deg):
    # pushing into the vertical edge at (+x, +y), turned turn_deg from -x toward -y (the inward
    # normal of the +x face is -x, of the +y face -y): the nearer face is at min(turn, 90 - turn)
    a = np.radians(turn_deg)
    push = np.array([[-np.cos(a), -np.sin(a), 0.0]])
    crease, deviation = push_on_surface(BOX, [[0.02, 0.03, 0.0]], push)
    assert np.degrees(crease[0]) == pytest.approx(90.0)
    assert np.degrees(deviation[0]) == pytest.approx(min(turn_deg, 90.0 - turn_deg), abs=1e-6)


def test_a_push_inside_a_face_deviates_by_its_angle_from_the_face_normal():
    inward = -np.array([1.0, 0.0, 0.0])
    tilted = np.array([-np.cos(np.radians(25)), 0.0, np.sin(np.radians(25))])
    crease, deviation = push_on_surface(BOX, [[0.02, 0.0, 0.0], [0.02, 0.01, -0.01]], np.stack([inward, tilted]))
    np.testing.assert_allclose(crease, [0.0, 0.0], atol=1e-6)  # two triangles of one face
    np.testing.assert_allclose(np.degrees(deviation), [0.0, 25.0], atol=1e-6)


def test_a_push_just_beside_an_edge_may_be_square_on_the_other_face():
    near_edge = [[0.02 - 1e-5, 0.03, 0.0]]  # on the +y face, 10 um from the +x face
    assert push_on_surface(BOX, near_edge, [[-1.0, 0.0, 0.0]])[1][0] == pytest.approx(0.0, abs=1e-9)
    crease, deviation = push_on_surface(BOX, near_edge, [[-1.0, 0.0, 0.0]], tol=1e-7)
    assert crease[0] == pytest.approx(0.0, abs=1e-9) and np.degrees(deviation[0]) == pytest.approx(90.0)
    farther = [[0.02 - 2e-3, 0.03, 0.0]]
    assert np.degrees(push_on_surface(BOX, farther, [[-1.0, 0.0, 0.0]])[1][0]) == pytest.approx(90.0)


def test_a_push_off_every_face_of_an_edge_is_rejected_a_push_on_a_face_is_not():
    edge = [[0.02, 0.03, 0.0]]
    diagonal = np.array([[-1.0, -1.0, 0.0]]) / np.sqrt(2.0)  # 45 degrees from both faces
    assert pushes_off_edge(faces_at(BOX, edge), diagonal)
    assert not pushes_off_edge(faces_at(BOX, edge), diagonal, limit_deg=50.0)  # within 50 degrees of a face
    assert not pushes_off_edge(faces_at(BOX, edge), [[-1.0, 0.0, 0.0]])  # square on the +x face
    tilted = [[-np.cos(np.radians(45)), 0.0, np.sin(np.radians(45))]]
    assert not pushes_off_edge(faces_at(BOX, [[0.02, 0.0, 0.0]]), tilted)  # inside a face: no edge to roll
    assert not pushes_off_edge([], np.zeros((0, 3)))
    with pytest.raises(ContactError, match=r"face_normals\[0\]"):
        pushes_off_edge([np.zeros((0, 3))], [[-1.0, 0.0, 0.0]])
