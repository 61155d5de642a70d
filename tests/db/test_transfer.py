"""Grasp transfer: principal-axes alignment (exact under rigid motion, stretched by extents) and roll."""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from graspplan.db.descriptor import PrincipalFrame, principal_frame
from graspplan.db.transfer import align_tcp_poses, roll_of
from graspplan.grasps.hypotheses import frames_from_approach

from .conftest import random_transform


def _poses(rng, n=6) -> np.ndarray:
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng.integers(1 << 31)).as_matrix()
    T[:, :3, 3] = rng.uniform(-0.05, 0.05, (n, 3))
    return T


def test_alignment_to_a_moved_copy_is_the_motion():
    rng = np.random.default_rng(11)
    mesh = trimesh.convex.convex_hull(rng.uniform(-1, 1, (40, 3)) * [0.05, 0.03, 0.015])
    poses = _poses(rng)
    for _ in range(3):
        T = random_transform(rng)
        moved = mesh.copy()
        moved.apply_transform(T)
        aligned = align_tcp_poses(poses, principal_frame(mesh), principal_frame(moved))
        np.testing.assert_allclose(aligned, T @ poses, atol=1e-9)


def test_alignment_stretches_positions_along_the_principal_axes():
    # two boxes with the same axes, the second twice as long: a grasp at 3 cm along the long axis
    # lands at 6 cm, one across the middle stays there, and no orientation changes
    short = principal_frame(trimesh.creation.box(extents=(0.08, 0.04, 0.02)))
    long = principal_frame(trimesh.creation.box(extents=(0.16, 0.04, 0.02)))
    np.testing.assert_allclose(long.extents / short.extents, [2.0, 1.0, 1.0], atol=1e-12)
    poses = _poses(np.random.default_rng(2), 4)
    poses[0, :3, 3] = [0.03, 0.0, 0.0]
    poses[1, :3, 3] = [0.0, 0.015, 0.008]
    aligned = align_tcp_poses(poses, short, long)
    # both frames share the same axes (up to signs that are the same for the two boxes)
    np.testing.assert_allclose(short.T_obj_principal, long.T_obj_principal, atol=1e-12)
    np.testing.assert_allclose(aligned[0, :3, 3], [0.06, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(aligned[1, :3, 3], [0.0, 0.015, 0.008], atol=1e-12)
    np.testing.assert_allclose(aligned[:, :3, :3], poses[:, :3, :3], atol=1e-12)


def test_alignment_between_different_frames_keeps_the_pose_relative_to_the_axes():
    rng = np.random.default_rng(5)
    T_a, T_b = random_transform(rng), random_transform(rng)
    a = PrincipalFrame(T_a, np.array([0.1, 0.05, 0.02]))
    b = PrincipalFrame(T_b, np.array([0.1, 0.05, 0.02]))
    poses = _poses(rng)
    aligned = align_tcp_poses(poses, a, b)
    np.testing.assert_allclose(np.linalg.inv(T_b) @ aligned, np.linalg.inv(T_a) @ poses, atol=1e-12)


def test_roll_reproduces_the_rotation():
    R = Rotation.random(50, random_state=4).as_matrix()
    rebuilt = frames_from_approach(R[:, :, 2], roll_of(R))
    np.testing.assert_allclose(rebuilt, R, atol=1e-12)
