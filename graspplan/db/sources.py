"""The objects a grasp database is built from: pool entries and folders of mesh files.

An :class:`ObjectSource` names an object (its ``source`` as the database records it), how to load
its mesh (a mesh file, with the scene loader's rules, or a primitive) and at what scale, and carries
a digest of its content, which keys the build's jobs.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import trimesh

from graspplan.errors import InputError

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


def pool_sources(pool: str, split: str | None, robots: list[str]) -> list[ObjectSource]:
    """The entries of a generated-benchmark pool (``split`` None: both splits)."""
    raise InputError(f"{pool!r} is neither a folder of meshes nor a known pool", field="--pool")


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
