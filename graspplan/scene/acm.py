"""The allowed-collision matrix: link pairs that self-collision checking skips.

Derived the way MoveIt's setup assistant does it: a pair is allowed when its links are joined by a
joint ("adjacent"), when they touch in the home pose ("default"), when they touch in nearly every
random configuration ("always"), or when they never touch in many random configurations ("never").
Computed once per robot and kept in memory (it takes about a second).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from itertools import combinations

import fcl
import numpy as np

from graspplan.scene.shapes import RobotShapes

log = logging.getLogger(__name__)

ACM_SAMPLES = 10_000  # MoveIt's default sampling density
ALWAYS_FRACTION = 0.95  # colliding in at least this fraction of samples counts as "always"
_BATCH = 1000
_CACHE: dict[tuple, AllowedCollisionMatrix] = {}


@dataclass(frozen=True)
class AllowedCollisionMatrix:
    """Link pairs excluded from self-collision checking, with the reason for each.

    Attributes:
        reasons: maps frozenset({link_a, link_b}) -> "adjacent" | "default" | "always" | "never".
        n_samples: random configurations used for the "always"/"never" verdicts.
    """

    reasons: dict[frozenset[str], str]
    n_samples: int

    def allows(self, link_a: str, link_b: str) -> bool:
        """Whether contact between two (different) links is allowed, i.e. not checked."""
        return frozenset((link_a, link_b)) in self.reasons


def random_configurations(robot, rng: np.random.Generator, m: int) -> np.ndarray:
    """(m, n_dof) configurations: arm joints uniform within their limits, hand joints from actuated
    coordinates u uniform within the hand's limits (so couplings hold, as on the real hand)."""
    Q = np.empty((m, robot.n_dof))
    arm = robot.arm_indices
    Q[:, arm] = rng.uniform(robot.lower[arm], robot.upper[arm], size=(m, len(arm)))
    hand = robot.hand
    U = rng.uniform(hand.u_lower, hand.u_upper, size=(m, hand.n_actuated))
    Q[:, robot.hand_indices] = np.array([hand.expand(u) for u in U]).reshape(m, -1)
    return Q


def shape_pairs(shapes: RobotShapes) -> np.ndarray:
    """(p, 2) indices of shape pairs on different links, i < j."""
    pairs = [(i, j) for i, j in combinations(range(len(shapes)), 2) if shapes.links[i] != shapes.links[j]]
    return np.array(pairs, dtype=int).reshape(-1, 2)


def pair_collisions(shapes: RobotShapes, pairs: np.ndarray, T_world_shapes: np.ndarray) -> np.ndarray:
    """Which shape pairs collide in each configuration.

    Args:
        shapes: the robot's shapes.
        pairs: (p, 2) shape indices.
        T_world_shapes: (m, k, 4, 4) shape poses.

    Returns:
        (m, p) bool.
    """
    centres = shapes.sphere_centres(T_world_shapes)
    gap = np.linalg.norm(centres[:, pairs[:, 0]] - centres[:, pairs[:, 1]], axis=-1)
    maybe = gap <= shapes.radius[pairs[:, 0]] + shapes.radius[pairs[:, 1]]
    hits = np.zeros(maybe.shape, dtype=bool)
    request = fcl.CollisionRequest()
    for c, p in zip(*np.nonzero(maybe)):
        i, j = pairs[p]
        a = shapes.place(i, T_world_shapes[c, i])
        b = shapes.place(j, T_world_shapes[c, j])
        hits[c, p] = fcl.collide(a, b, request, fcl.CollisionResult()) > 0
    return hits


def compute_acm(robot, shapes: RobotShapes, *, n_samples: int = ACM_SAMPLES, seed: int = 0) -> AllowedCollisionMatrix:
    """Derive the allowed-collision matrix of a robot from adjacency and random sampling.

    Args:
        robot: a :class:`graspplan.robot.RobotModel`.
        shapes: its collision shapes.
        n_samples: random configurations (:func:`random_configurations`).
        seed: seeds the sampler, so the matrix is reproducible.
    """
    reasons: dict[frozenset[str], str] = {}
    links = sorted(set(shapes.links))
    for a, b in combinations(links, 2):
        if frozenset((a, b)) in robot.adjacent_links:
            reasons[frozenset((a, b))] = "adjacent"
    pairs = shape_pairs(shapes)
    pair_links = [frozenset((shapes.links[i], shapes.links[j])) for i, j in pairs]

    def link_hits(T_links: np.ndarray) -> dict[frozenset[str], np.ndarray]:
        hits = pair_collisions(shapes, pairs, shapes.world_poses(T_links))
        out: dict[frozenset[str], np.ndarray] = {}
        for p, key in enumerate(pair_links):
            out[key] = out.get(key, False) | hits[:, p]
        return out

    for key, hit in link_hits(robot.link_transforms(robot.q_home)[None]).items():
        if hit[0] and key not in reasons:
            reasons[key] = "default"
    rng = np.random.default_rng(seed)
    counts = {key: 0 for key in pair_links}
    for start in range(0, n_samples, _BATCH):
        m = min(_BATCH, n_samples - start)
        Q = random_configurations(robot, rng, m)
        for key, hit in link_hits(robot.link_transforms_batch(Q)).items():
            counts[key] += int(np.count_nonzero(hit))
    for key, count in counts.items():
        if key in reasons:
            continue
        if count == 0:
            reasons[key] = "never"
        elif count >= ALWAYS_FRACTION * n_samples:
            reasons[key] = "always"
    log.info(
        "ACM of %s: %d link pairs allowed (%s) from %d samples",
        robot.name,
        len(reasons),
        ", ".join(f"{r} {sum(v == r for v in reasons.values())}" for r in ("adjacent", "default", "always", "never")),
        n_samples,
    )
    return AllowedCollisionMatrix(reasons=reasons, n_samples=n_samples)


def acm_for(robot, shapes: RobotShapes) -> AllowedCollisionMatrix:
    """The robot's allowed-collision matrix, computed once per robot (name and URDF) per process."""
    key = (robot.name, str(robot.urdf_path))
    if key not in _CACHE:
        _CACHE[key] = compute_acm(robot, shapes)
    return _CACHE[key]
