"""Self-collision of a robot alone (no scene): which checked link pairs touch, per configuration.

The same pairs :class:`graspplan.scene.CollisionWorld` checks against each other (shape pairs on
different links that the allowed-collision matrix does not allow), decided by the same broad and
narrow phases (:func:`graspplan.scene.acm.pair_collisions`), but reported per link pair, which is
what a robot's setup needs: is a pose free, and which pairs collide most often.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspplan.scene.acm import AllowedCollisionMatrix, acm_for, pair_collisions, shape_pairs
from graspplan.scene.shapes import RobotShapes

_BATCH = 500


@dataclass(frozen=True, eq=False)
class SelfCollision:
    """The checked self-collision pairs of a robot.

    Attributes:
        robot: the :class:`graspplan.robot.RobotModel`.
        shapes: its collision shapes.
        acm: the allowed-collision matrix in use.
        pairs: (p, 2) shape index pairs that are checked.
        link_pairs: (l,) the distinct (link_a, link_b) pairs of ``pairs``, sorted.
        pair_link: (p,) index into ``link_pairs`` of each shape pair.
    """

    robot: object
    shapes: RobotShapes
    acm: AllowedCollisionMatrix
    pairs: np.ndarray
    link_pairs: tuple[tuple[str, str], ...]
    pair_link: np.ndarray

    @classmethod
    def of(cls, robot, acm: AllowedCollisionMatrix | None = None) -> SelfCollision:
        """The robot's checked pairs under ``acm`` (default: its cached matrix, :func:`acm_for`)."""
        shapes = RobotShapes.from_robot(robot)
        acm = acm_for(robot, shapes) if acm is None else acm
        pairs = np.array([(i, j) for i, j in shape_pairs(shapes) if not acm.allows(shapes.links[i], shapes.links[j])],
                         dtype=int).reshape(-1, 2)
        keys = [tuple(sorted((shapes.links[i], shapes.links[j]))) for i, j in pairs]
        link_pairs = tuple(sorted(set(keys)))
        index = {key: k for k, key in enumerate(link_pairs)}
        return cls(robot, shapes, acm, pairs, link_pairs, np.array([index[k] for k in keys], dtype=int))

    def link_pair_hits(self, Q: np.ndarray) -> np.ndarray:
        """(m, l) bool: which link pairs collide in each configuration of Q (m, n_dof)."""
        Q = np.asarray(Q, dtype=float).reshape(-1, self.robot.n_dof)
        out = np.zeros((len(Q), len(self.link_pairs)), dtype=bool)
        if not len(self.pairs):
            return out
        for start in range(0, len(Q), _BATCH):
            T_shapes = self.shapes.world_poses(self.robot.link_transforms_batch(Q[start:start + _BATCH]))
            hits = pair_collisions(self.shapes, self.pairs, T_shapes)
            for p in np.flatnonzero(hits.any(axis=0)):
                out[start:start + len(hits), self.pair_link[p]] |= hits[:, p]
        return out

    def in_collision(self, q: np.ndarray) -> bool:
        """Whether configuration q (n_dof,) collides with itself."""
        return bool(self.link_pair_hits(q[None]).any())

    def colliding_pairs(self, q: np.ndarray) -> tuple[tuple[str, str], ...]:
        """The link pairs that collide in configuration q (n_dof,)."""
        return tuple(pair for pair, hit in zip(self.link_pairs, self.link_pair_hits(q[None])[0]) if hit)
