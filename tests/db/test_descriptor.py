"""The shape descriptor: pose invariance, documented scale behaviour, D2 against its closed form."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from graspplan.db.descriptor import (
    D2_BINS, D2_MAX, DESCRIPTOR_LENGTH, SIZE_WEIGHT, descriptor_distance, principal_frame, shape_descriptor)

from .conftest import random_transform


def _asymmetric_mesh() -> trimesh.Trimesh:
    """The convex hull of 40 random points in a 10 x 6 x 3 cm box: no symmetry, so its principal
    frame is unique (signs included)."""
    rng = np.random.default_rng(3)
    return trimesh.convex.convex_hull(rng.uniform(-1, 1, (40, 3)) * [0.05, 0.03, 0.015])


def test_d2_of_a_sphere_matches_its_closed_form():
    # Surface points of a sphere of radius R: pair distances have density d / (2 R^2) on [0, 2R], mean
    # 4R/3; over the mean, r = 3d / (4R) has density 8r/9 on [0, 1.5]. Each bin's mass is its integral.
    descriptor = shape_descriptor(trimesh.creation.icosphere(subdivisions=4, radius=0.05))
    edges = np.minimum(np.linspace(0.0, D2_MAX, D2_BINS + 1), 1.5)
    expected = 4.0 / 9.0 * (edges[1:] ** 2 - edges[:-1] ** 2)
    assert descriptor.d2.sum() == pytest.approx(1.0)
    assert 0.5 * np.abs(descriptor.d2 - expected).sum() < 0.01
    # a solid sphere of radius R has the moments of inertia of a cube of side sqrt(2.4) R
    assert descriptor.extents == pytest.approx([np.sqrt(2.4) * 0.05] * 3, rel=2e-3)


def test_descriptor_is_invariant_to_pose():
    rng = np.random.default_rng(7)
    mesh = _asymmetric_mesh()
    reference = shape_descriptor(mesh)
    for _ in range(5):
        T = random_transform(rng)
        moved = mesh.copy()
        moved.apply_transform(T)
        descriptor = shape_descriptor(moved)
        np.testing.assert_allclose(descriptor.vector(), reference.vector(), atol=1e-9)
        assert descriptor_distance(descriptor.vector(), reference.vector()[None])[0] < 1e-9
        # the principal frame moves with the mesh (no sign flip: the shape is asymmetric)
        np.testing.assert_allclose(descriptor.frame.T_obj_principal, T @ reference.frame.T_obj_principal, atol=1e-9)


def test_descriptor_under_scale_shifts_only_the_size():
    mesh = _asymmetric_mesh()
    reference = shape_descriptor(mesh)
    for s in (0.5, 1.7, 3.0):
        scaled = mesh.copy()
        scaled.apply_scale(s)
        descriptor = shape_descriptor(scaled)
        v, v0 = descriptor.vector(), reference.vector()
        np.testing.assert_allclose(v[: D2_BINS + 2], v0[: D2_BINS + 2], atol=1e-9)  # D2 and aspect ratios
        assert v[D2_BINS + 2] == pytest.approx(v0[D2_BINS + 2] + np.log(s), abs=1e-9)
        np.testing.assert_allclose(descriptor.extents, s * reference.extents, rtol=1e-9)
        assert descriptor_distance(v, v0[None])[0] == pytest.approx(SIZE_WEIGHT * abs(np.log(s)), abs=1e-9)


def test_descriptor_tells_shapes_apart_and_ignores_the_triangulation():
    box = trimesh.creation.box(extents=(0.05, 0.05, 0.10))
    cylinder = trimesh.creation.cylinder(radius=0.025, height=0.10, sections=40)
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    stored = np.array([shape_descriptor(m).vector() for m in (box, cylinder, sphere)])
    assert stored.shape == (3, DESCRIPTOR_LENGTH)
    # the same shapes triangulated otherwise: other surface samples, the same nearest shape
    queries = (box.subdivide().subdivide(), trimesh.creation.cylinder(radius=0.025, height=0.10, sections=12),
               trimesh.creation.icosphere(subdivisions=2, radius=0.05))
    for expected, query in enumerate(queries):
        distances = descriptor_distance(shape_descriptor(query).vector(), stored)
        assert int(np.argmin(distances)) == expected
        others = np.delete(distances, expected)
        assert distances[expected] < 0.3 * others.min()


def test_principal_frame_orders_axes_by_extent():
    box = trimesh.creation.box(extents=(0.02, 0.09, 0.05))
    frame = principal_frame(box)
    np.testing.assert_allclose(frame.extents, [0.09, 0.05, 0.02], atol=1e-12)
    R = frame.T_obj_principal[:3, :3]
    np.testing.assert_allclose(np.abs(R), np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]]), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
