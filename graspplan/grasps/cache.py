"""Disk cache of grasp sets under a content hash of what they were built from.

The key is a SHA-256 over the object mesh (vertex and face arrays of the scaled mesh, so the scale
is part of it), a fingerprint of the hand (see :func:`hand_fingerprint`) and the synthesis
parameters (canonical JSON). Change any of them and the key changes, so the set is rebuilt; nothing
is ever invalidated by time. The directory is, in order: the ``cache_dir`` argument, the
``GRASPPLAN_CACHE`` environment variable, ``~/.cache/graspplan``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from graspplan.errors import InputError
from graspplan.grasps.grasp_set import FORMAT_VERSION, GraspSet
from graspplan.scene.digest import mesh_digest

log = logging.getLogger(__name__)

CACHE_ENV = "GRASPPLAN_CACHE"
DEFAULT_CACHE_DIR = Path("~/.cache/graspplan")


@dataclass(frozen=True)
class CachedGraspSet:
    """A grasp set and where it came from.

    Attributes:
        grasp_set: the set.
        path: its file in the cache.
        hit: True if it was loaded from the cache, False if it was built now.
    """

    grasp_set: GraspSet
    path: Path
    hit: bool


def resolve_cache_dir(cache_dir: str | os.PathLike | None = None) -> Path:
    """The cache directory: argument, else $GRASPPLAN_CACHE, else ~/.cache/graspplan."""
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    from_env = os.environ.get(CACHE_ENV)
    return Path(from_env).expanduser() if from_env else DEFAULT_CACHE_DIR.expanduser()


def hand_fingerprint(robot) -> dict:
    """What identifies a hand for caching: robot and hand names, the URDF text, pre-shapes, TCP.

    The URDF text carries every joint, limit and collision shape of the hand; pre-shapes and the
    TCP frame live in the robot description outside the URDF, so they are added explicitly.
    """
    hand = robot.hand
    urdf = Path(robot.urdf_path).read_bytes()
    return {
        "robot": robot.name,
        "hand": hand.name,
        "urdf_sha256": hashlib.sha256(urdf).hexdigest(),
        "preshapes": {name: np.asarray(u, float).round(12).tolist() for name, u in sorted(hand.preshapes.items())},
        "T_palm_tcp": np.asarray(hand.T_palm_tcp, float).round(12).tolist(),
    }


def content_key(mesh: trimesh.Trimesh, hand_spec: dict, params: dict) -> str:
    """Hex SHA-256 over (format version, mesh digest, hand fingerprint, parameters)."""
    payload = json.dumps(
        {"format": FORMAT_VERSION, "mesh": mesh_digest(mesh), "hand": hand_spec, "params": params},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(payload.encode()).hexdigest()


def load_or_build(
    key: str, build: Callable[[], GraspSet], cache_dir: str | os.PathLike | None = None
) -> CachedGraspSet:
    """Load the set stored under ``key``, or call ``build()`` and store its result.

    An unreadable cache file (truncated, older format) is logged and rebuilt, never trusted.
    """
    path = resolve_cache_dir(cache_dir) / "grasp_sets" / f"{key}.npz"
    if path.is_file():
        try:
            grasp_set = GraspSet.load_npz(path)
        except InputError as exc:
            log.warning("ignoring unreadable cached grasp set: %s", exc)
        else:
            if grasp_set.key == key:
                log.info("grasp set %s loaded from cache (%d grasps)", key[:12], len(grasp_set))
                return CachedGraspSet(grasp_set, path, hit=True)
            log.warning("cached grasp set %s holds key %s; rebuilding", path, grasp_set.key[:12])
    grasp_set = build()
    grasp_set.save_npz(path)
    log.info("grasp set %s built and cached at %s (%d grasps)", key[:12], path, len(grasp_set))
    return CachedGraspSet(grasp_set, path, hit=False)
