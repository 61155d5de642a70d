"""Where a point lies on a mesh's surface: the faces that meet there (one inside a face, two on an
edge, more at a vertex), and whether a push along a direction is a push on one of those faces."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh

from graspplan.errors import ContactError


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


def push_angles(face_normals: np.ndarray, inward: np.ndarray) -> tuple[float, float]:
    """How a push along the unit direction ``inward`` (3,) into the object meets the surface where
    the faces of outward normals ``face_normals`` (k >= 1, 3) meet (:func:`adjacent_face_normals`).

    Returns:
        (crease, deviation) [rad]: the largest angle between those faces (0 inside a face or on a
        flat or smooth patch; an edge's or a vertex's sharpness), and the angle between the push
        and the nearest inward normal of those faces (0 for a push square on a face; on an edge,
        how far the push is from every face that meets there: such a push holds only while the
        edge does not roll along the finger).
    """
    crease = np.arccos(np.clip(np.min(face_normals @ face_normals.T), -1.0, 1.0))
    deviation = np.arccos(np.clip(np.max(-face_normals @ inward), -1.0, 1.0))
    return float(crease), float(deviation)


EDGE_CONTACT_ANGLE_DEG = 20.0  # faces meeting at more than this form an edge; a push this far off them slips


def pushes_off_edge(face_normals: Sequence[np.ndarray], inward: np.ndarray,
                    limit_deg: float = EDGE_CONTACT_ANGLE_DEG) -> bool:
    """Whether any of n pushes along ``inward`` (n, 3), each where the faces of outward normals
    ``face_normals[i]`` (k_i >= 1, 3) meet (what closing found at a contact:
    ``HandContact.face_normals``; one frame for both), is on an edge or a vertex whose faces meet
    at more than ``limit_deg`` and more than ``limit_deg`` from every face meeting there: such a
    contact holds only while the object does not turn (the smallest turn rolls the edge along
    the finger)."""
    limit = np.radians(limit_deg)
    for index, (normals, push) in enumerate(zip(face_normals, np.asarray(inward, float).reshape(-1, 3))):
        if len(normals) == 0:
            raise ContactError("expected the outward normals of at least one face at every contact, got none",
                               field=f"face_normals[{index}]")
        crease, deviation = push_angles(np.asarray(normals, float), push)
        if crease > limit and deviation > limit:
            return True
    return False
