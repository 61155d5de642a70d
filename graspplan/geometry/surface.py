"""Where a point lies on a mesh's surface: the faces that meet there (one inside a face, two on an
edge, more at a vertex), and whether a push along a direction is a push on one of those faces."""

from __future__ import annotations

import numpy as np
import trimesh


def adjacent_face_normals(mesh: trimesh.Trimesh, point: np.ndarray, triangle: int, tol: float = 1e-7) -> np.ndarray:
    """Outward normals (k, 3) of the faces within ``tol`` [m] of ``point``, a point on the surface;
    ``triangle`` (the closest face) comes first."""
    candidates = np.array([f for f in mesh.triangles_tree.intersection(np.r_[point - tol, point + tol])
                           if f != triangle], dtype=int)
    faces = [triangle]
    if len(candidates):
        on = trimesh.triangles.closest_point(mesh.triangles[candidates], np.repeat(point[None, :], len(candidates), 0))
        faces += list(candidates[np.linalg.norm(on - point, axis=1) <= tol])
    return mesh.face_normals[faces]


FEATURE_TOL_M = 5e-4  # a contact this near an edge may push square on either face


def face_deviation(mesh: trimesh.Trimesh, points: np.ndarray, inward: np.ndarray,
                   tol: float = FEATURE_TOL_M) -> np.ndarray:
    """Angles [rad] (n,) between each push direction ``inward`` (n, 3), unit, into the object at
    ``points`` (n, 3) on the surface, and the nearest inward normal of the faces within ``tol`` [m]
    of the point: 0 for a push square on a face; on an edge or a vertex, how far the push is from
    every face that meets there (a push there holds only while the feature does not roll off the
    finger)."""
    points = np.asarray(points, float).reshape(-1, 3)
    inward = np.asarray(inward, float).reshape(-1, 3)
    if len(points) == 0:
        return np.zeros(0)
    closest, _, triangles = trimesh.proximity.closest_point(mesh, points)
    cosines = [np.max(-adjacent_face_normals(mesh, c, int(t), tol) @ d) for c, t, d in zip(closest, triangles, inward)]
    return np.arccos(np.clip(cosines, -1.0, 1.0))
