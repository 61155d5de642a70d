"""Pad contacts: where a flat finger pad really pushes on the object.

A pad lying on a face touches it over a patch, and the nearest point fcl reports is an arbitrary
point of that patch; two opposite pads then get contact points that are not opposite, and the grasp
looks weaker (or not in force closure) for no physical reason. The centre of pressure of a uniformly
pressed patch is its centroid, so a pad contact is placed there: the finger's surface points lying
within ``tol`` of the object surface form the patch, their closest surface points are averaged and
the average is projected back onto the surface (normal: the inward normal of that face). Combined
with the soft-finger model (the patch also resists torsion about the normal), this is how a
two-jaw grasp can be in force closure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

_SAMPLES_PER_LINK = 400


@dataclass(frozen=True)
class PadContact:
    """A pad's contact: position on the object surface [m] and unit inward normal, object frame."""

    position: np.ndarray
    normal: np.ndarray


class PadPatches:
    """Contact patches of finger links on one object (object frame = world frame).

    Args:
        robot: the robot model (the hand's finger links and their collision meshes are used).
        mesh: the object, object frame [m].
        tol: a finger surface point within this distance [m] of the object belongs to the patch.
    """

    def __init__(self, robot, mesh: trimesh.Trimesh, tol: float = 1.5e-3):
        self.hand = robot.hand
        self.mesh = mesh
        self.tol = tol
        self._row = {name: i for i, name in enumerate(self.hand.link_names)}
        rng = np.random.default_rng(0)  # fixed samples: a property of the hand, not of a run
        finger_links = {name for f in self.hand.fingers for name in f.link_names}
        self._p_link: dict[str, np.ndarray] = {}
        for shape in robot.collision_shapes:
            if shape.link not in finger_links:
                continue
            samples, _ = trimesh.sample.sample_surface(shape.mesh, _SAMPLES_PER_LINK, seed=rng)
            points = np.vstack([shape.mesh.vertices, samples])
            p_link = points @ shape.T_link_shape[:3, :3].T + shape.T_link_shape[:3, 3]
            self._p_link[shape.link] = np.vstack([self._p_link.get(shape.link, np.zeros((0, 3))), p_link])

    def centre(
        self, link: str, T_obj_link: np.ndarray, p_contact: np.ndarray, n_contact: np.ndarray
    ) -> PadContact:
        """The patch-centroid contact of ``link`` at pose T_obj_link (4, 4).

        ``p_contact`` and ``n_contact`` (the single contact found when closing) pick the face:
        only link points near its tangent plane are tested, and they are returned unchanged when
        no patch is found (a point or edge contact).
        """
        p_obj = self._p_link[link] @ T_obj_link[:3, :3].T + T_obj_link[:3, 3]
        near_plane = np.abs((p_obj - p_contact) @ n_contact) <= 2 * self.tol
        candidates = p_obj[near_plane]
        if len(candidates) == 0:
            return PadContact(p_contact, n_contact)
        closest, dist, _ = trimesh.proximity.closest_point(self.mesh, candidates)
        patch = closest[dist <= self.tol]
        if len(patch) == 0:
            return PadContact(p_contact, n_contact)
        point, _, face = trimesh.proximity.closest_point(self.mesh, patch.mean(axis=0)[None])
        return PadContact(point[0], -self.mesh.face_normals[face[0]])

    def link_pose(self, u: np.ndarray, T_obj_palm: np.ndarray, link: str) -> np.ndarray:
        """(4, 4) pose of ``link`` for hand coordinates u and palm pose T_obj_palm."""
        return self.hand.link_transforms(u, T_obj_palm)[self._row[link]]
