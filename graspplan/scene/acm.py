"""The allowed-collision matrix: link pairs that self-collision checking skips.

Derived the way MoveIt's setup assistant does it: a pair is allowed when its links are joined by a
joint ("adjacent"), when they touch in the home pose ("default"), when they touch in nearly every
random configuration ("always"), or when they never touch in many random configurations ("never").
Computed once per robot (one to a few seconds), kept in memory and on disk under
``$GRASPPLAN_CACHE/acm`` (default ``~/.cache/graspplan/acm``), keyed by a digest of everything
it depends on: the URDF, the collision shapes, the joint limits, the hand couplings and the
sampling parameters.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import fcl
import numpy as np

from graspplan.atomic import write_text_atomic
from graspplan.robot.urdf import default_cache_dir
from graspplan.scene.broad_phase import SELF, SELF_HIT, moving_table, pair_table, pose_candidates, static_table
from graspplan.scene.shapes import RobotShapes

log = logging.getLogger(__name__)

ACM_SAMPLES = 10_000  # MoveIt's default sampling density
ALWAYS_FRACTION = 0.95  # colliding in at least this fraction of samples counts as "always"
_BATCH = 1000
_CACHE_FORMAT = "acm-1"  # bump when the derivation changes, so old files are not reused
_CACHE: dict[str, AllowedCollisionMatrix] = {}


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
    rows = np.arange(len(shapes))
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    candidates, poses, _ = pose_candidates(
        np.ascontiguousarray(T_world_shapes, dtype=float), moving_table(shapes, rows), static_table(()),
        pair_table(shapes, rows, pairs, np.zeros((len(rows), 0), dtype=bool)), False)
    hits = np.zeros((len(T_world_shapes), len(pairs)), dtype=bool)
    request = fcl.CollisionRequest()
    for n, (c, kind, p, _) in enumerate(candidates.tolist()):
        if kind == SELF_HIT:
            hits[c, p] = True
        elif kind == SELF:
            first, second = pairs[p]
            a = shapes.place(first, poses[n, 0])
            b = shapes.place(second, poses[n, 1])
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


def _digest(robot, shapes: RobotShapes, n_samples: int, seed: int) -> str:
    """Hex digest of everything the matrix depends on."""
    h = hashlib.sha256()

    def add(*parts) -> None:
        for part in parts:
            h.update(np.ascontiguousarray(part).tobytes() if isinstance(part, np.ndarray) else repr(part).encode())

    add(_CACHE_FORMAT, robot.name, n_samples, seed, ALWAYS_FRACTION)
    add(Path(robot.urdf_path).read_bytes(), sorted(sorted(p) for p in robot.adjacent_links))
    add(robot.lower, robot.upper, robot.q_home, robot.arm_indices, robot.hand_indices)
    hand = robot.hand
    add(hand.u_lower, hand.u_upper, np.array([hand.expand(e) for e in np.eye(hand.n_actuated)]))
    for shape in robot.collision_shapes:
        add(shape.link, shape.kind, shape.params, shape.T_link_shape, np.asarray(shape.mesh.vertices, dtype=float))
    return h.hexdigest()[:24]


def _read(path: Path) -> AllowedCollisionMatrix | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        reasons = {frozenset((a, b)): reason for a, b, reason in data["pairs"]}
        return AllowedCollisionMatrix(reasons=reasons, n_samples=int(data["n_samples"]))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        log.warning("ignoring unreadable ACM cache file %s: %s", path, exc)
        return None


def _write(path: Path, acm: AllowedCollisionMatrix) -> None:
    pairs = sorted([*sorted(key), reason] for key, reason in acm.reasons.items())
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, json.dumps({"n_samples": acm.n_samples, "pairs": pairs}, indent=1))
    except OSError as exc:  # a read-only cache only costs time
        log.warning("cannot write ACM cache file %s: %s", path, exc)


def acm_for(robot, shapes: RobotShapes) -> AllowedCollisionMatrix:
    """The robot's allowed-collision matrix, computed once and cached in memory and on disk."""
    digest = _digest(robot, shapes, ACM_SAMPLES, 0)
    if digest in _CACHE:
        return _CACHE[digest]
    path = default_cache_dir().parent / "acm" / f"{robot.name}-{digest}.json"
    acm = _read(path)
    if acm is None:
        acm = compute_acm(robot, shapes)
        _write(path, acm)
    _CACHE[digest] = acm
    return acm
