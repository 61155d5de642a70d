"""Where a hand's fingertips are and how wide it opens, from its collision geometry.

A finger's fingertip is its most distal link that has collision geometry; the fingertip point is
the centre of that link's collision shapes (the middle of its pad). The aperture of a pre-shape is
the largest gap between two fingertips' geometry: what the hand can close around.
"""

from __future__ import annotations

from itertools import combinations

import fcl
import numpy as np

from graspplan.robot.geometry import fcl_geometry, fcl_transform


def fingertip_links(robot) -> tuple[str | None, ...]:
    """Per finger of ``robot.hand``: its most distal link with collision geometry (None if no
    link of the finger has any)."""
    hand = robot.hand
    with_shapes = {s.link for s in robot.collision_shapes}
    out = []
    for finger in hand.fingers:
        links = [link for link in finger.link_names if link in with_shapes]
        out.append(max(links, key=hand.link_names.index) if links else None)
    return tuple(out)


def fingertip_points(robot, U: np.ndarray, T_world_palm: np.ndarray | None = None) -> np.ndarray:
    """Fingertip points (m, n_fingers, 3) [m] for actuated coordinates U (m, n_actuated), the palm
    at T_world_palm (4, 4; identity: palm frame). NaN for a finger without collision geometry."""
    hand = robot.hand
    U = np.asarray(U, dtype=float).reshape(-1, hand.n_actuated)
    T = hand.link_transforms_batch(U, np.eye(4) if T_world_palm is None else T_world_palm)
    out = np.full((len(U), len(hand.fingers), 3), np.nan)
    for f, link in enumerate(fingertip_links(robot)):
        if link is None:
            continue
        shapes = [s for s in robot.collision_shapes if s.link == link]
        p_link = np.mean([s.T_link_shape[:3, :3] @ s.mesh.centroid + s.T_link_shape[:3, 3] for s in shapes], axis=0)
        i = hand.link_names.index(link)
        out[:, f] = T[:, i, :3, :3] @ p_link + T[:, i, :3, 3]
    return out


def aperture(robot, u: np.ndarray) -> float:
    """The largest gap [m] between the collision geometry of two fingertips at actuated
    coordinates u (n_actuated,); 0 for a hand with fewer than two fingertips."""
    hand = robot.hand
    T = hand.link_transforms(np.asarray(u, dtype=float), np.eye(4))
    objects = []
    for link in fingertip_links(robot):
        if link is None:
            continue
        T_link = T[hand.link_names.index(link)]
        objects.append([fcl.CollisionObject(fcl_geometry(s), fcl_transform(T_link @ s.T_link_shape))
                        for s in robot.collision_shapes if s.link == link])
    gaps = [min(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()) for a in first for b in second)
            for first, second in combinations(objects, 2)]
    return max(max(gaps, default=0.0), 0.0)
