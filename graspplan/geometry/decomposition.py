"""Convex decomposition of object meshes: the one set of convex parts every physics world builds.

Physics engines simulate moving bodies robustly only as convex shapes, so a concave object (a mug,
a ring, a bowl) must be given as several convex parts, or its hull fills its hollows: a ring's hole
closes, a mug's handle cannot be reached through. :func:`convex_parts` gives those parts, and both
physics worlds (:mod:`graspplan.sim.bullet_world` for its dynamic bodies, :mod:`graspplan.sim.mjcf`
for every mesh) build their collision shapes from it, so they simulate the same geometry.

A mesh in several connected parts is taken as its author's decomposition (meshes shipped as convex
decompositions, like pybullet_data's ``*_vhacd.obj`` or ``mug_col.obj``, come as such parts): each
part becomes its convex hull, as the physics worlds always built them. A mesh in one piece becomes
its hull when it is (nearly) convex: its hull's volume at most ``concavity_ratio`` times its own,
or not watertight (its volume then means nothing; the scene loader gives such a target as its hull
anyway). A concave watertight mesh in one piece is decomposed by CoACD (Wei et al., "Approximate convex decomposition for
3D meshes with collision-aware concavity and tree search", SIGGRAPH 2022; the ``coacd`` package),
which keeps its hollows within ``threshold`` (CoACD's concavity bound, a fraction of the part's
size). CoACD is slow (minutes for a mug on a loaded 2-core machine), so decompositions are cached
on disk by content (the mesh's vertices and faces and the parameters) under
``$GRASPPLAN_CACHE/decompositions`` and in memory for the life of the mesh.

:func:`simulated_mesh` gives the same parts as one mesh (each part a closed shell of its own), the
geometry planning and grasp analysis use for a target so that they see what physics simulates: its
:func:`convex_parts` are those parts again.
"""

from __future__ import annotations

import hashlib
import logging
import os
import weakref
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from graspplan.atomic import atomic_path

log = logging.getLogger(__name__)

DECOMPOSITION_VERSION = 1  # part of the cache key: raise it when the way parts are made changes


@dataclass(frozen=True)
class DecompositionParams:
    """How concave parts are decomposed.

    Attributes:
        concavity_ratio: a watertight part whose convex hull exceeds its volume by more than this
            factor is decomposed (> 1); others become their hull.
        threshold: CoACD's concavity threshold (in (0, 1]; smaller keeps hollows more exactly with
            more parts).
        max_parts: most convex parts per decomposed part (CoACD's ``max_convex_hull``, >= 1).
        seed: CoACD's random seed (its tree search is randomised).
    """

    concavity_ratio: float = 1.05
    threshold: float = 0.05
    max_parts: int = 16
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.concavity_ratio > 1.0:
            raise ValueError(f"concavity_ratio: expected a value > 1, got {self.concavity_ratio}")
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold: expected a value in (0, 1], got {self.threshold}")
        if self.max_parts < 1:
            raise ValueError(f"max_parts: expected an integer >= 1, got {self.max_parts}")


# Parts of the meshes seen so far, while the mesh lives, recomputed when its data changes (trimesh's
# hash follows it): the trials of a verdict rebuild worlds around the same objects.
_MEMORY: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def convex_parts(mesh: trimesh.Trimesh, params: DecompositionParams | None = None, *,
                 cache_dir: str | os.PathLike | None = None) -> tuple[trimesh.Trimesh, ...]:
    """The convex parts (in the mesh's frame, each a closed convex trimesh) a body of ``mesh``
    is simulated as: one hull per connected part of a mesh in several parts, else the mesh's hull
    when it is nearly convex or not watertight, else its CoACD decomposition (see the module). Deterministic; cached by content (``cache_dir``, default
    ``$GRASPPLAN_CACHE``, in its ``decompositions`` folder)."""
    params = params or DecompositionParams()
    memo = _MEMORY.get(mesh)
    if memo is not None and memo[0] == (hash(mesh), params):
        return memo[1]
    pieces = mesh.split(only_watertight=False)
    if len(pieces) > 1:
        result = tuple(piece.convex_hull for piece in pieces)
    elif mesh.is_watertight and mesh.volume > 0 and mesh.convex_hull.volume > params.concavity_ratio * mesh.volume:
        result = tuple(_decomposed(mesh, params, cache_dir))
    else:
        result = (mesh.convex_hull,)
    _MEMORY[mesh] = ((hash(mesh), params), result)
    return result


def simulated_mesh(mesh: trimesh.Trimesh, params: DecompositionParams | None = None, *,
                   cache_dir: str | os.PathLike | None = None) -> trimesh.Trimesh:
    """The convex parts of ``mesh`` (:func:`convex_parts`) as one mesh in the mesh's frame: every part
    a closed convex shell, no vertex shared between parts (so the mesh splits back into exactly
    these parts, and :func:`convex_parts` of it gives them again), watertight, its volume the sum
    of the parts'. A mesh whose parts are one hull is that hull. Where parts overlap (CoACD's hulls
    of neighbouring pieces may, slightly), a shell lies inside another part: a point outside the
    union is nearest a point of the union's boundary, so distances and closest points from outside
    are those of the simulated solid."""
    params = params or DecompositionParams()
    parts = convex_parts(mesh, params, cache_dir=cache_dir)
    if len(parts) == 1:
        result = parts[0]
    else:
        offsets = np.cumsum([0] + [len(p.vertices) for p in parts])
        result = trimesh.Trimesh(np.concatenate([p.vertices for p in parts]),
                                 np.concatenate([p.faces + offsets[k] for k, p in enumerate(parts)]), process=False)
    _MEMORY[result] = ((hash(result), params), parts)  # its parts are these: no split, no new hulls
    return result


def _key(piece: trimesh.Trimesh, params: DecompositionParams) -> str:
    h = hashlib.sha256()
    h.update(f"v{DECOMPOSITION_VERSION} {sorted(asdict(params).items())}".encode())
    h.update(np.ascontiguousarray(piece.vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(piece.faces, dtype="<i8").tobytes())
    return h.hexdigest()


def _cache_dir(cache_dir) -> Path:
    from graspplan.grasps.cache import resolve_cache_dir

    return resolve_cache_dir(cache_dir) / "decompositions"


def _decomposed(piece: trimesh.Trimesh, params: DecompositionParams, cache_dir) -> list[trimesh.Trimesh]:
    """CoACD's convex parts of a concave watertight piece, from the disk cache when there."""
    path = _cache_dir(cache_dir) / f"{_key(piece, params)}.npz"
    if path.is_file():
        with np.load(path) as data:
            return _unpack(data["vertices"], data["faces"], data["vertex_offsets"], data["face_offsets"])
    import coacd

    coacd.set_log_level("error")
    log.info("convex decomposition of a concave mesh part (%d faces; cached once done)", len(piece.faces))
    raw = coacd.run_coacd(coacd.Mesh(np.asarray(piece.vertices, float), np.asarray(piece.faces, np.int64)),
                          threshold=params.threshold, max_convex_hull=params.max_parts, seed=params.seed)
    hulls = [trimesh.Trimesh(np.asarray(v, float), np.asarray(f, np.int64)).convex_hull for v, f in raw]
    vertex_offsets = np.cumsum([0] + [len(h.vertices) for h in hulls])
    face_offsets = np.cumsum([0] + [len(h.faces) for h in hulls])
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as out:
            np.savez(out, vertices=np.concatenate([h.vertices for h in hulls]),
                     faces=np.concatenate([h.faces for h in hulls]), vertex_offsets=vertex_offsets,
                     face_offsets=face_offsets)
    return _unpack(np.concatenate([h.vertices for h in hulls]), np.concatenate([h.faces for h in hulls]),
                   vertex_offsets, face_offsets)


def _unpack(vertices, faces, vertex_offsets, face_offsets) -> list[trimesh.Trimesh]:
    return [trimesh.Trimesh(vertices[vertex_offsets[k]:vertex_offsets[k + 1]],
                            faces[face_offsets[k]:face_offsets[k + 1]], process=False)
            for k in range(len(vertex_offsets) - 1)]
