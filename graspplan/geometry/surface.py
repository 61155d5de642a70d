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


def push_on_surface(mesh: trimesh.Trimesh, points: np.ndarray, inward: np.ndarray,
                    tol: float = FEATURE_TOL_M) -> tuple[np.ndarray, np.ndarray]:
    """How pushes meet the surface at ``points`` (n, 3), along unit directions ``inward`` (n, 3)
    into the object.

    Returns:
        (crease, deviation), each (n,) [rad]: the largest angle between the faces within ``tol`` [m]
        of the point (0 inside a face or on a flat or smooth patch; an edge's or a vertex's
        sharpness), and the angle between the push and the nearest inward normal of those faces (0
        for a push square on a face; on an edge, how far the push is from every face that meets
        there: such a push holds only while the edge does not roll along the finger).
    """
    points = np.asarray(points, float).reshape(-1, 3)
    inward = np.asarray(inward, float).reshape(-1, 3)
    crease, deviation = np.zeros(len(points)), np.zeros(len(points))
    if len(points) == 0:
        return crease, deviation
    closest, _, triangles = trimesh.proximity.closest_point(mesh, points)
    for k, (c, t, d) in enumerate(zip(closest, triangles, inward)):
        normals = adjacent_face_normals(mesh, c, int(t), tol)
        crease[k] = np.arccos(np.clip(np.min(normals @ normals.T), -1.0, 1.0))
        deviation[k] = np.arccos(np.clip(np.max(-normals @ d), -1.0, 1.0))
    return crease, deviation


EDGE_CONTACT_ANGLE_DEG = 20.0  # faces meeting at more than this form an edge; a push this far off them slips


def pushes_off_edge(mesh: trimesh.Trimesh, points: np.ndarray, inward: np.ndarray,
                    limit_deg: float = EDGE_CONTACT_ANGLE_DEG) -> bool:
    """Whether any push at ``points`` (n, 3) along ``inward`` (n, 3), on an edge or a vertex whose
    faces meet at more than ``limit_deg``, is more than ``limit_deg`` from every face meeting there:
    such a contact holds only while the object does not turn (the smallest turn rolls the edge
    along the finger)."""
    limit = np.radians(limit_deg)
    crease, deviation = push_on_surface(mesh, points, inward)
    return bool(np.any(deviation[crease > limit] > limit))
