"""The object pools of the generated benchmark, and its development and evaluation splits.

Three pools, every entry with a stable id:

- ``random_urdfs``: pybullet_data's 1,000 random shapes, ``random_urdfs/000`` to
  ``random_urdfs/999`` (the mesh ``random_urdfs/NNN/NNN.obj``). A few of them cannot be used
  (no triangles, or not watertight with a convex hull far from the shape): loading them raises
  :class:`~graspplan.errors.SceneError` with the reason, as a scene naming them would.
- ``named``: pybullet_data's named meshes, ``named/duck``, ``named/teddy``, ``named/mug``,
  ``named/lego``, ``named/soccer_ball``, ``named/torus``, ``named/bunny``.
- ``primitives``: ``primitives/box_00`` .. ``box_19``, ``cylinder_00`` .. ``cylinder_19``,
  ``capsule_00`` .. ``capsule_19`` and ``primitives/sphere``. An entry is a shape, not a size:
  its proportions are drawn once from a generator seeded by its kind and number (so they never
  change), and its size is chosen when it is used, like any other entry's (below).

The splits share no entry: **development** is random_urdfs 000-499 and the primitives (tune on
these), **evaluation** is random_urdfs 500-999 and the named meshes (report on these, never tune).
A caller always names the split it draws from.

Scale rule: an entry has no size of its own. :meth:`PoolEntry.scale_for_width` gives the scale at
which its graspable width, the smallest width of its convex hull across a horizontal axis when it
rests in a given orientation (or across any axis without one), equals a chosen width [m]; the scene
generator picks that width as a fraction of the hand's aperture. :func:`min_width` measures it.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from graspplan.errors import InputError
from graspplan.robot.geometry import primitive_mesh
from graspplan.scene.objects import PYBULLET_DATA_PREFIX, Primitive, load_mesh
from graspplan.scene.schema import MeshSpec

log = logging.getLogger(__name__)

POOLS = ("random_urdfs", "named", "primitives")
SPLITS = ("development", "evaluation")
RANDOM_URDF_COUNT = 1000
EVALUATION_RANDOM_FIRST = 500  # random_urdfs 500-999 are the evaluation split's
PRIMITIVES_PER_KIND = 20

# name -> (path inside pybullet_data, use the convex hull on purpose). The lego brick is not
# watertight (the shipped scenes take its hull too); the others are closed meshes.
NAMED_MESHES = {
    "duck": ("duck_vhacd.obj", False),
    "teddy": ("teddy2_VHACD_CHs.obj", False),
    "mug": ("objects/mug_col.obj", False),
    "lego": ("lego/lego.obj", True),
    "soccer_ball": ("soccerball.obj", False),
    "torus": ("torus/torus_textured.obj", False),
    "bunny": ("bunny.obj", False),
}

# Proportions of the primitives at scale 1 (each entry's own values are drawn in these ranges):
# boxes 1 x a x b with a, b in _BOX_ASPECT; cylinders and capsules of diameter 1 with a
# (cylindrical) length in _CYLINDER_LENGTH / _CAPSULE_LENGTH.
_BOX_ASPECT = (1.0, 2.5)
_CYLINDER_LENGTH = (0.6, 3.0)
_CAPSULE_LENGTH = (0.4, 2.5)
_PRIMITIVE_KINDS = ("box", "cylinder", "capsule")


@dataclass(frozen=True)
class PoolEntry:
    """One object of a pool: a shape with a stable id, without a size.

    Attributes:
        id: the stable id, ``<pool>/<name>`` (e.g. "random_urdfs/042", "named/duck",
            "primitives/box_07").
        pool: one of :data:`POOLS`.
        split: "development" or "evaluation".
        mesh_path: the mesh as a scene file names it (``pybullet_data:<path>``); None for a
            primitive.
        convex_hull: the scene takes the mesh's convex hull on purpose (a mesh known not to be
            watertight).
        primitive: the primitive at scale 1 (params [m] at scale 1); None for a mesh.
    """

    id: str
    pool: str
    split: str
    mesh_path: str | None = None
    convex_hull: bool = False
    primitive: Primitive | None = None

    @property
    def name(self) -> str:
        """A short name for objects made of this entry ("blob_042", "duck", "box_07")."""
        tail = self.id.split("/", 1)[1]
        return f"blob_{tail}" if self.pool == "random_urdfs" else tail

    def geometry(self, scale: float) -> dict:
        """The geometry keys of a scene-file object of this entry at ``scale`` (> 0): ``{"mesh":
        {...}}`` or ``{"primitive": {...}}`` (a primitive's lengths multiplied by the scale)."""
        if not scale > 0:
            raise InputError(f"expected a scale > 0, got {scale!r}", field="scale")
        if self.primitive is None:
            mesh = {"path": self.mesh_path, "scale": float(f"{scale:.6g}")}
            if self.convex_hull or _unit_load(self)[1]:
                mesh["convex_hull"] = True  # said on purpose: the scene loader takes the hull silently
            return {"mesh": mesh}
        kind, p = self.primitive.kind, [round(float(scale) * v, 6) for v in self.primitive.params]
        if kind == "box":
            return {"primitive": {"type": "box", "extents": p}}
        if kind == "sphere":
            return {"primitive": {"type": "sphere", "radius": p[0]}}
        return {"primitive": {"type": kind, "radius": p[0], "height": p[1]}}

    def mesh(self) -> trimesh.Trimesh:
        """The entry's mesh at scale 1, as a scene loads it (watertight; a copy, yours to change).

        Raises:
            SceneError: the mesh file cannot be used (no triangles, not watertight and badly
                approximated by its hull), naming the entry.
        """
        return _unit_load(self)[0].copy()

    def scale_for_width(self, width: float, R_world_obj: np.ndarray | None = None) -> float:
        """The scale at which the entry's graspable width is ``width`` [m]: its smallest width
        across a horizontal axis when it rests rotated by R_world_obj (3, 3), or across any axis
        when R_world_obj is None (see :func:`min_width`)."""
        if not width > 0:
            raise InputError(f"expected a width > 0 m, got {width!r}", field="width")
        return float(width) / min_width(_unit_load(self)[0], R_world_obj)


def _random_entry(i: int) -> PoolEntry:
    split = "evaluation" if i >= EVALUATION_RANDOM_FIRST else "development"
    return PoolEntry(f"random_urdfs/{i:03d}", "random_urdfs", split,
                     mesh_path=f"{PYBULLET_DATA_PREFIX}random_urdfs/{i:03d}/{i:03d}.obj")


def _primitive_entries() -> list[PoolEntry]:
    entries = []
    for k, kind in enumerate(_PRIMITIVE_KINDS):
        for i in range(PRIMITIVES_PER_KIND):
            rng = np.random.default_rng([k, i])  # fixed per entry: a shape that never changes
            if kind == "box":
                params = (1.0, *(float(v) for v in rng.uniform(*_BOX_ASPECT, size=2)))
            else:
                length = _CYLINDER_LENGTH if kind == "cylinder" else _CAPSULE_LENGTH
                params = (0.5, float(rng.uniform(*length)))
            entries.append(PoolEntry(f"primitives/{kind}_{i:02d}", "primitives", "development",
                                     primitive=Primitive(kind, params)))
    entries.append(PoolEntry("primitives/sphere", "primitives", "development", primitive=Primitive("sphere", (0.5,))))
    return entries


@functools.cache
def _all_entries() -> dict[str, PoolEntry]:
    entries = [_random_entry(i) for i in range(RANDOM_URDF_COUNT)]
    entries += [PoolEntry(f"named/{name}", "named", "evaluation", mesh_path=f"{PYBULLET_DATA_PREFIX}{path}",
                          convex_hull=hull) for name, (path, hull) in NAMED_MESHES.items()]
    entries += _primitive_entries()
    return {e.id: e for e in entries}


def check_split(split: str, field: str = "split") -> str:
    """``split`` if it is one of :data:`SPLITS`, else InputError listing them."""
    if split not in SPLITS:
        raise InputError(f"unknown split {split!r}; splits: {', '.join(SPLITS)}", field=field)
    return split


def pool_entries(split: str | None = None, pool: str | None = None) -> tuple[PoolEntry, ...]:
    """The entries of a split and/or a pool (None: all), in id order within each pool."""
    if split is not None:
        check_split(split)
    if pool is not None and pool not in POOLS:
        raise InputError(f"unknown pool {pool!r}; pools: {', '.join(POOLS)}", field="pool")
    return tuple(e for e in _all_entries().values()
                 if (split is None or e.split == split) and (pool is None or e.pool == pool))


def get_entry(entry_id: str, split: str | None = None, field: str = "entry") -> PoolEntry:
    """The entry with id ``entry_id``; with ``split``, it must belong to that split.

    Raises:
        InputError: no such entry (saying what ids look like), or it belongs to the other split.
    """
    entry = _all_entries().get(entry_id)
    if entry is None:
        raise InputError(
            f"no pool entry {entry_id!r}; ids are random_urdfs/000 .. random_urdfs/{RANDOM_URDF_COUNT - 1}, "
            f"named/{{{','.join(NAMED_MESHES)}}}, primitives/{{box,cylinder,capsule}}_00 .. "
            f"_{PRIMITIVES_PER_KIND - 1:02d} and primitives/sphere", field=field)
    if split is not None and entry.split != check_split(split):
        raise InputError(f"pool entry {entry_id!r} belongs to the {entry.split} split, not the {split} split "
                         "(the splits are never mixed)", field=field)
    return entry


class _NoHullWarning(logging.Filter):
    """Drops the scene loader's "not watertight; using its convex hull" warning: for a pool entry
    the hull is recorded instead (and written into scene files as ``convex_hull: true``)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "using its convex hull" not in record.getMessage()


@functools.lru_cache(maxsize=256)
def _unit_load(entry: PoolEntry) -> tuple[trimesh.Trimesh, bool]:
    """(the entry's mesh at scale 1, whether the loader replaced the file's mesh by its hull)."""
    if entry.primitive is not None:
        return primitive_mesh(entry.primitive.kind, entry.primitive.params), False
    loader_log = logging.getLogger("graspplan.scene.objects")
    quiet = _NoHullWarning()
    loader_log.addFilter(quiet)
    try:
        mesh, description = load_mesh(MeshSpec(path=entry.mesh_path, convex_hull=entry.convex_hull), source=entry.id)
    finally:
        loader_log.removeFilter(quiet)
    return mesh, description.endswith("(convex hull)")


def min_width(mesh: trimesh.Trimesh, R_world_obj: np.ndarray | None = None) -> float:
    """The smallest width [m] of a mesh's convex hull: across any axis (R_world_obj None), or
    across a horizontal axis of the world when the mesh is rotated by R_world_obj (3, 3).

    With a rotation, the hull's vertices are projected on the horizontal plane and the width of
    that convex polygon is taken over its edge normals, where the smallest width of a convex
    polygon always lies (rotating calipers): exact. Without one, the hull's face normals are tried,
    which is exact when the narrowest pair of supporting planes touches a face (the usual case)
    and otherwise an upper bound within a few per cent.
    """
    vertices = np.asarray(mesh.convex_hull.vertices, dtype=float)
    if R_world_obj is None:
        normals = np.asarray(mesh.convex_hull.face_normals, dtype=float)
    else:
        xy = (vertices @ np.asarray(R_world_obj, dtype=float).T)[:, :2]
        polygon = xy[ConvexHull(xy).vertices]
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
        vertices = polygon
    spans = vertices @ normals.T
    return float(np.min(spans.max(axis=0) - spans.min(axis=0)))


def pool_summary() -> dict[str, dict[str, int]]:
    """Entry counts per split and pool (for documentation and checks)."""
    out: dict[str, dict[str, int]] = {s: {} for s in SPLITS}
    for e in _all_entries().values():
        out[e.split][e.pool] = out[e.split].get(e.pool, 0) + 1
    return out


__all__ = ["NAMED_MESHES", "POOLS", "SPLITS", "PoolEntry", "check_split", "get_entry", "min_width",
           "pool_entries", "pool_summary"]
