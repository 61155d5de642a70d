"""The objects a grasp database is built from: pool entries and folders of mesh files.

An :class:`ObjectSource` names an object (its ``source`` as the database records it), how to load
its mesh (a mesh file, with the scene loader's rules, or a primitive) and at what scale, and carries
a digest of its content, which keys the build's jobs.
"""

from __future__ import annotations

import hashlib
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import trimesh

from graspplan.errors import InputError

log = logging.getLogger(__name__)

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf", ".dae")


@dataclass(frozen=True)
class ObjectSource:
    """Where an object's mesh comes from and at what scale.

    Attributes:
        source: what the database calls it: a pool entry id ("random_urdfs/042") or a mesh file path.
        scale: factor applied to the source mesh (> 0).
        mesh_path: the mesh file (a path or ``pybullet_data:<path>``), None for a primitive.
        primitive: (kind, params at scale 1 [m]) of a primitive entry, None for a mesh file.
        convex_hull: take the mesh's convex hull on purpose (a mesh known not to be watertight).
        digest: SHA-256 of the mesh file's bytes (or of the primitive's description).
    """

    source: str
    scale: float
    mesh_path: str | None = None
    primitive: tuple[str, tuple[float, ...]] | None = None
    convex_hull: bool = False
    digest: str = ""

    def load(self) -> trimesh.Trimesh:
        """The scaled mesh, as a scene would load it (object frame [m]).

        Raises:
            SceneError: the mesh file cannot be read or used (naming the source).
        """
        from graspplan.robot.geometry import primitive_mesh
        from graspplan.scene.objects import load_mesh
        from graspplan.scene.schema import MeshSpec

        if self.primitive is not None:
            kind, params = self.primitive
            return primitive_mesh(kind, tuple(self.scale * p for p in params))
        mesh, _ = load_mesh(MeshSpec(path=self.mesh_path, scale=float(self.scale), convex_hull=self.convex_hull),
                            source=self.source)
        return mesh


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def folder_sources(folder: str | os.PathLike, scale: float = 1.0) -> list[ObjectSource]:
    """Every mesh file (:data:`MESH_SUFFIXES`) under ``folder`` (recursively, sorted), at ``scale``.

    Raises:
        InputError: not a folder, or a folder without mesh files.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError("not a folder of meshes (nor a pool name)", source=folder, field="--pool")
    if not scale > 0:
        raise InputError(f"expected a scale > 0, got {scale!r}", field="--scale")
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise InputError(f"no mesh files ({', '.join(MESH_SUFFIXES)}) in the folder", source=folder, field="--pool")
    return [ObjectSource(str(p.resolve()), float(scale), mesh_path=str(p.resolve()), digest=file_digest(p))
            for p in files]


def pool_width(robots: list[str]) -> float:
    """The graspable width [m] a database gives every pool entry built for ``robots``: the middle of
    the scene generator's range (:data:`graspplan.scene.generate.WIDTH_FRACTION` of a hand's widest
    aperture) for the hand with the narrowest aperture, so that every hand of the build can take
    every object, and one object row serves all the hands.

    Raises:
        RobotError: an unknown robot (naming ``--hands``).
    """
    from graspplan.robot import load_robot
    from graspplan.robot.aperture import widest_aperture
    from graspplan.scene.generate import MIN_WIDTH_M, WIDTH_FRACTION

    if not robots:
        raise InputError("expected at least one hand (a robot name such as panda_barrett)", field="--hands")
    apertures = []
    for name in robots:
        try:
            apertures.append(widest_aperture(load_robot(name)).width_m)
        except InputError as exc:
            raise type(exc)(exc.message, source=exc.source, field=exc.field or "--hands") from None
    return max(MIN_WIDTH_M, 0.5 * (WIDTH_FRACTION[0] + WIDTH_FRACTION[1]) * min(apertures))


def pool_sources(pool: str, split: str | None, robots: list[str], limit: int | None = None) -> list[ObjectSource]:
    """The entries of a generated-benchmark pool (:mod:`graspplan.scene.pools`; ``split`` None:
    both splits), in id order (the first ``limit`` of them; None: all), each at the scale where its
    smallest width across any axis is :func:`pool_width` (an entry has no size of its own). An
    entry whose mesh cannot be used keeps scale 1: its build task fails on the same mesh and the
    database records the reason.

    Raises:
        InputError: an unknown pool or split (listing the known ones); RobotError: an unknown robot.
    """
    from graspplan.errors import SceneError
    from graspplan.scene.objects import resolve_mesh_path
    from graspplan.scene.pools import POOLS, check_split, pool_entries

    if pool not in POOLS:
        raise InputError(f"{pool!r} is neither a folder of meshes nor a known pool (pools: {', '.join(POOLS)})",
                         field="--pool")
    if split is not None:
        check_split(split, field="--split")
    width = pool_width(robots)
    sources = []
    for entry in pool_entries(split, pool)[:limit]:
        try:
            scale = entry.scale_for_width(width)
        except SceneError as exc:
            log.info("pool entry %s cannot be used (%s); its build task will record why", entry.id, exc)
            scale = 1.0
        if entry.primitive is not None:
            params = tuple(float(v) for v in entry.primitive.params)
            digest = hashlib.sha256(repr((entry.primitive.kind, params)).encode()).hexdigest()
            sources.append(ObjectSource(entry.id, scale, primitive=(entry.primitive.kind, params), digest=digest))
        else:
            sources.append(ObjectSource(entry.id, scale, mesh_path=entry.mesh_path, convex_hull=entry.convex_hull,
                                        digest=file_digest(resolve_mesh_path(entry.mesh_path, None))))
    return sources


def load_query_mesh(path: str | os.PathLike, scale: float = 1.0) -> trimesh.Trimesh:
    """A query mesh file, loaded and scaled as a scene loads its meshes (watertight, or its convex
    hull where that is faithful).

    Raises:
        InputError: a scale <= 0; SceneError: a file that is missing, unreadable or unusable.
    """
    from graspplan.scene.objects import load_mesh
    from graspplan.scene.schema import MeshSpec

    if not scale > 0:
        raise InputError(f"expected a scale > 0, got {scale!r}", field="--scale")
    mesh, _ = load_mesh(MeshSpec(path=str(Path(path).resolve()), scale=float(scale)), source=path, field="MESH")
    return mesh
