"""Scene objects: the target and the obstacles, loaded from mesh files or built as primitives.

Meshes come from files in assorted units (pybullet_data's mug is in metres, its random blobs need a
scale of about 0.015), so every mesh has a scale. A mesh that is not watertight has no inside, so
neither collision depth nor a centre of mass is defined for it: it is replaced by its convex hull
(with a warning) when the hull hugs the mesh, and rejected otherwise.

A mesh is refused at load (one :class:`~graspplan.errors.SceneError` naming the scene file and the
mesh's key) when it cannot be a solid: non-finite vertices, more than MAX_MESH_FACES triangles, a
scaled size outside [MIN_SIZE_M, MAX_SIZE_M], vertices on a line or in a plane (thinner than
MIN_SIZE_M across), or no volume once made watertight.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from graspplan.errors import SceneError
from graspplan.geometry.plane import SupportPlane
from graspplan.ranges import MAX_SIZE_M, MIN_SIZE_M
from graspplan.robot.geometry import primitive_mesh
from graspplan.schema import check_named_file
from graspplan.scene.schema import BoxSpec, CapsuleSpec, CylinderSpec, MeshSpec, ObjectSpec, PoseSpec, SphereSpec

log = logging.getLogger(__name__)

PYBULLET_DATA_PREFIX = "pybullet_data:"
# Collision BVHs, convex hulls, surface sampling and the start-overlap check all grow with the
# triangle count; collision meshes of objects have thousands, a million is a scanned model.
MAX_MESH_FACES = 1_000_000
# A solid of MIN_SIZE_M across has a volume of about MIN_SIZE_M^3 / 6; below a thousandth of it, a
# watertight mesh encloses nothing (its sides cancel).
MIN_VOLUME_M3 = 1e-3 * MIN_SIZE_M**3
# The convex hull may stand in for a non-watertight mesh when hull surface samples lie, on average,
# within this fraction of the object's size of the original surface.
HULL_SAFE_MEAN_GAP = 0.05
_HULL_SAMPLES = 400


@dataclass(frozen=True)
class Primitive:
    """A primitive shape in its own frame, centred on the origin, axis along z.

    Attributes:
        kind: "box" | "sphere" | "cylinder" | "capsule".
        params: box: full extents (x, y, z) [m]; sphere: (r,); cylinder and capsule: (r, length
            of the cylindrical part along z) [m].
    """

    kind: str
    params: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class SceneObject:
    """A rigid object placed in the world.

    Attributes:
        name: unique within the scene.
        mesh: the geometry as a triangle mesh in the object frame [m] (watertight).
        T_world_obj: (4, 4) pose of the object frame in the world.
        mass: [kg]; 0 for static obstacles.
        friction: Coulomb friction coefficient (unit-free).
        torsional_friction: torsional friction coefficient [m] (soft-finger contact).
        center_of_mass: (3,) in the object frame [m], from the mesh (uniform density).
        source: where the geometry came from: "<mesh path> scale <s>" or "primitive <kind> <params>".
        primitive: the exact primitive when the object is one (fcl and pybullet then use it
            directly), else None.
        support: the plane the object rests on, in the object frame (a scene's target: the table,
            bin floor or board under it, see :mod:`graspplan.scene.support`), else None.
    """

    name: str
    mesh: trimesh.Trimesh
    T_world_obj: np.ndarray
    mass: float
    friction: float
    torsional_friction: float
    center_of_mass: np.ndarray
    source: str
    primitive: Primitive | None = None
    support: SupportPlane | None = None

    @property
    def mesh_world(self) -> trimesh.Trimesh:
        """A copy of the mesh in world coordinates."""
        return self.mesh.copy().apply_transform(self.T_world_obj)


def transform_from_xyz_rpy(xyz, rpy) -> np.ndarray:
    """(4, 4) transform from a translation [m] and fixed-axis roll, pitch, yaw [rad]; SceneError if
    any value is not finite (fcl and pybullet must never see one)."""
    values = np.asarray([*xyz, *rpy], dtype=float)
    if values.shape != (6,) or not np.all(np.isfinite(values)):
        raise SceneError(f"expected a finite pose (xyz, rpy), got {values.tolist()}", field="pose")
    roll, pitch, yaw = (float(a) for a in rpy)
    T = trimesh.transformations.euler_matrix(roll, pitch, yaw, axes="sxyz")
    T[:3, 3] = np.asarray(xyz, dtype=float)
    return T


def transform_from_pose(pose: PoseSpec) -> np.ndarray:
    """(4, 4) transform of a :class:`PoseSpec`."""
    return transform_from_xyz_rpy(pose.xyz, pose.rpy)


def resolve_mesh_path(path: str, base_dir: str | os.PathLike | None) -> Path:
    """Turn a scene's mesh path into a file path (``pybullet_data:`` prefix, or relative to base_dir)."""
    if path.startswith(PYBULLET_DATA_PREFIX):
        import pybullet_data

        return Path(pybullet_data.getDataPath()) / path[len(PYBULLET_DATA_PREFIX) :]
    resolved = Path(path).expanduser()
    if not resolved.is_absolute() and base_dir is not None:
        resolved = Path(base_dir) / resolved
    return resolved


def primitive_from_spec(spec: BoxSpec | SphereSpec | CylinderSpec | CapsuleSpec) -> Primitive:
    if isinstance(spec, BoxSpec):
        return Primitive("box", tuple(float(e) for e in spec.extents))
    if isinstance(spec, SphereSpec):
        return Primitive("sphere", (float(spec.radius),))
    return Primitive(spec.type, (float(spec.radius), float(spec.height)))


def _hull_hugs_mesh(mesh: trimesh.Trimesh, hull: trimesh.Trimesh) -> tuple[bool, float]:
    """Whether the hull surface stays close to the mesh surface (mean gap / object size)."""
    rng = np.random.default_rng(0)  # fixed: the verdict must not change between loads
    samples, _ = trimesh.sample.sample_surface(hull, _HULL_SAMPLES, seed=rng)
    _, gap, _ = trimesh.proximity.closest_point(mesh, samples)
    ratio = float(np.mean(gap) / max(np.max(mesh.extents), 1e-12))
    return ratio <= HULL_SAFE_MEAN_GAP, ratio


def _check_solid(mesh: trimesh.Trimesh, path: Path, source, field: str) -> None:
    """SceneError unless the (scaled) mesh can bound a solid of a valid size."""
    def refuse(reason: str) -> SceneError:
        return SceneError(f"mesh {path} {reason}", source=source, field=field)

    vertices = np.asarray(mesh.vertices[np.unique(mesh.faces)], dtype=float)
    if not np.all(np.isfinite(vertices)):
        raise refuse("has non-finite vertex coordinates")
    size = float(np.max(np.ptp(vertices, axis=0)))
    if size > MAX_SIZE_M:
        raise refuse(f"is {size:.4g} m across once scaled, more than {MAX_SIZE_M:g} m (is the scale right?)")
    centred = vertices - vertices.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]
    spans = np.ptp(centred @ axes.T, axis=0)  # extents along the principal axes, largest first
    thin = int(np.sum(spans < MIN_SIZE_M))
    if thin:
        shape = {1: "flat: its vertices lie in a plane", 2: "a line: its vertices lie on a line",
                 3: "a point: its vertices coincide"}[thin]
        raise refuse(f"is {shape} (thinner than {MIN_SIZE_M * 1000:g} mm across once scaled); an object "
                     "needs a volume")


def load_mesh(mesh_spec: MeshSpec, *, base_dir=None, source=None, field: str = "mesh") -> tuple[trimesh.Trimesh, str]:
    """Load and scale a mesh file; make it watertight (convex hull where safe).

    Args:
        mesh_spec: path and scale.
        base_dir: directory relative paths are resolved against (the scene file's).
        source, field: named in errors (the scene file and the key path of the mesh).

    Returns:
        (mesh in the object frame [m], source description).

    Raises:
        SceneError: missing or unreadable file, empty mesh, a mesh that cannot be a solid (see the
            module docstring), or a non-watertight mesh whose convex hull would not be a faithful
            stand-in.
    """
    path = resolve_mesh_path(mesh_spec.path, base_dir)
    check_named_file(path, source=source, field=f"{field}.path", what="mesh file", error=SceneError)
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise SceneError(f"cannot read mesh {path}: {exc}", source=source, field=f"{field}.path") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise SceneError(f"mesh {path} has no triangles", source=source, field=f"{field}.path")
    if len(mesh.faces) > MAX_MESH_FACES:
        raise SceneError(f"mesh {path} has {len(mesh.faces)} triangles, more than {MAX_MESH_FACES} (use a "
                         "simplified collision mesh)", source=source, field=f"{field}.path")
    scale = np.broadcast_to(np.asarray(mesh_spec.scale, dtype=float), (3,))
    mesh.apply_transform(np.diag([*scale, 1.0]))
    _check_solid(mesh, path, source, f"{field}.path")
    if not mesh.is_watertight:
        # Texture seams split vertices; merging them makes most real meshes watertight.
        mesh.merge_vertices(merge_tex=True, merge_norm=True)
    description = f"{mesh_spec.path} scale {np.asarray(mesh_spec.scale).tolist()}"
    if mesh_spec.convex_hull:
        mesh, description = mesh.convex_hull, description + " (convex hull)"
    elif not mesh.is_watertight:
        hull = mesh.convex_hull
        safe, gap = _hull_hugs_mesh(mesh, hull)
        if not safe:
            raise SceneError(
                f"mesh {path} is not watertight and its convex hull departs from it by {gap:.0%} of its "
                f"size on average (limit {HULL_SAFE_MEAN_GAP:.0%}); use a watertight collision mesh",
                source=source,
                field=f"{field}.path",
            )
        log.warning("%s: %s: mesh %s is not watertight; using its convex hull", source, field, path)
        mesh = hull
        description += " (convex hull)"
    elif mesh.volume < 0:
        mesh.invert()
    if not mesh.volume > MIN_VOLUME_M3:
        raise SceneError(f"mesh {path} encloses no volume ({mesh.volume:.3g} m^3); an object needs one",
                         source=source, field=f"{field}.path")
    return mesh, description


def build_object(spec: ObjectSpec, *, base_dir=None, source=None, field: str = "object") -> SceneObject:
    """Build a :class:`SceneObject` from its spec (loading the mesh file if it has one)."""
    primitive = None
    if spec.mesh is not None:
        mesh, description = load_mesh(spec.mesh, base_dir=base_dir, source=source, field=f"{field}.mesh")
    else:
        primitive = primitive_from_spec(spec.primitive)
        mesh = primitive_mesh(primitive.kind, primitive.params)
        description = f"primitive {primitive.kind} {list(primitive.params)}"
    center_of_mass = np.asarray(mesh.center_mass, dtype=float) if primitive is None else np.zeros(3)
    try:
        T_world_obj = transform_from_pose(spec.pose)
    except SceneError as exc:
        raise SceneError(exc.message, source=source, field=f"{field}.pose") from None
    return SceneObject(
        name=spec.name,
        mesh=mesh,
        T_world_obj=T_world_obj,
        mass=float(spec.mass),
        friction=float(spec.friction),
        torsional_friction=float(spec.torsional_friction),
        center_of_mass=center_of_mass,
        source=description,
        primitive=primitive,
    )
