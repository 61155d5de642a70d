"""Link geometry: collision shapes (primitives or convex hulls) and visual meshes of a robot.

A mesh collision element becomes the convex hull of its (scaled) vertices, which is what pybullet
uses for a URDF mesh collision, so fcl and pybullet check the same geometry.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np
import trimesh

from graspplan.errors import RobotError
from graspplan.robot.urdf import UrdfGeometry

SHAPE_KINDS = ("box", "sphere", "cylinder", "capsule", "convex")
_DEFAULT_RGBA = np.array([0.8, 0.8, 0.8, 1.0])


@dataclass(frozen=True, eq=False)
class LinkShape:
    """One collision shape of a link.

    Attributes:
        link: link name; link_index: its row in ``RobotModel.link_transforms``.
        kind: "box" | "sphere" | "cylinder" | "capsule" | "convex".
        params: box: full extents (x, y, z); sphere: (r,); cylinder/capsule: (r, length along z)
            (a capsule's length excludes its end caps); convex: ().
        mesh: the shape as a triangle mesh in the shape frame (the hull itself for "convex").
        T_link_shape: (4, 4) pose of the shape in the link frame.
    """

    link: str
    link_index: int
    kind: str
    params: tuple[float, ...]
    mesh: trimesh.Trimesh
    T_link_shape: np.ndarray


@dataclass(frozen=True, eq=False)
class VisualShape:
    """One visual element of a link: a mesh file (None for primitives), the mesh itself (scaled),
    its scale (3,), pose T_link_visual (4, 4) and colour rgba (4,)."""

    link: str
    link_index: int
    mesh_path: Path | None
    mesh: trimesh.Trimesh
    scale: np.ndarray
    T_link_visual: np.ndarray
    rgba: np.ndarray


def primitive_mesh(kind: str, params: tuple[float, ...]) -> trimesh.Trimesh:
    """Triangle mesh of a primitive, centred on its frame (cylinder/capsule axis along z)."""
    if kind == "box":
        return trimesh.creation.box(extents=params)
    if kind == "sphere":
        return trimesh.creation.icosphere(subdivisions=2, radius=params[0])
    if kind == "cylinder":
        return trimesh.creation.cylinder(radius=params[0], height=params[1], sections=32)
    if kind == "capsule":
        return trimesh.creation.capsule(height=params[1], radius=params[0], count=[16, 16])
    raise ValueError(f"not a primitive: {kind}")


def load_mesh(path: Path, scale: np.ndarray) -> trimesh.Trimesh:
    """Load a mesh file as one Trimesh (scenes are concatenated), in metres, scaled. A file that
    declares its unit (COLLADA's ``<unit meter=...>``) is converted to metres, as pybullet does;
    files without one (STL, OBJ, ...) are taken as metres. RobotError if unreadable."""
    try:
        # geometry only: colours come from the URDF, textures are never used
        mesh = trimesh.load(path, force="mesh", process=False, skip_materials=True)
        if isinstance(mesh, trimesh.Trimesh) and mesh.units not in (None, "meters"):
            mesh.convert_units("meters")
    except Exception as exc:  # trimesh raises many types for broken files
        raise RobotError(f"cannot read mesh: {exc}", source=path) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.vertices) == 0:
        raise RobotError("mesh has no vertices", source=path)
    mesh.apply_scale(scale)
    return mesh


def collision_shape(geom: UrdfGeometry, link: str, link_index: int) -> LinkShape:
    """LinkShape of one URDF collision element (a mesh becomes its convex hull)."""
    if geom.kind == "mesh":
        hull = load_mesh(geom.mesh_path, geom.scale).convex_hull
        return LinkShape(link, link_index, "convex", (), hull, geom.T_link_geom)
    return LinkShape(link, link_index, geom.kind, geom.params, primitive_mesh(geom.kind, geom.params), geom.T_link_geom)


def visual_shape(geom: UrdfGeometry, link: str, link_index: int) -> VisualShape:
    """VisualShape of one URDF visual element."""
    if geom.kind == "mesh":
        mesh = load_mesh(geom.mesh_path, geom.scale)
    else:
        mesh = primitive_mesh(geom.kind, geom.params)
    rgba = _DEFAULT_RGBA if geom.rgba is None else geom.rgba
    return VisualShape(link, link_index, geom.mesh_path, mesh, geom.scale, geom.T_link_geom, rgba)


def visual_from_collision(shape: LinkShape) -> VisualShape:
    """A collision shape drawn as a visual (in the default colour): the stand-in for a visual mesh
    that cannot be read."""
    return VisualShape(shape.link, shape.link_index, None, shape.mesh, np.ones(3), shape.T_link_shape, _DEFAULT_RGBA)


def fcl_geometry(shape: LinkShape) -> fcl.CollisionGeometry:
    """The fcl geometry of a LinkShape, in the shape frame: an fcl primitive or an fcl.Convex."""
    if shape.kind == "box":
        return fcl.Box(*shape.params)
    if shape.kind == "sphere":
        return fcl.Sphere(shape.params[0])
    if shape.kind == "cylinder":
        return fcl.Cylinder(shape.params[0], shape.params[1])
    if shape.kind == "capsule":
        return fcl.Capsule(shape.params[0], shape.params[1])
    if shape.kind == "convex":
        faces = np.asarray(shape.mesh.faces, dtype=np.int64)
        flat = np.hstack([np.full((len(faces), 1), 3, dtype=np.int64), faces]).ravel()
        return fcl.Convex(np.asarray(shape.mesh.vertices, dtype=float), len(faces), flat)
    raise RobotError(f"unknown shape kind {shape.kind!r}; expected one of {', '.join(SHAPE_KINDS)}",
                     field=f"{shape.link}.kind")


def fcl_transform(T: np.ndarray) -> fcl.Transform:
    """fcl.Transform of a (4, 4) homogeneous transform."""
    return fcl.Transform(T[:3, :3], T[:3, 3])


_PROBE = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform())


def shape_object_points(shape: fcl.CollisionObject, obj: fcl.CollisionObject, result: fcl.DistanceResult,
                        distance: float) -> tuple[np.ndarray, np.ndarray]:
    """World points (on the shape (3,), on the object (3,)) nearest each other, from the result of
    ``fcl.distance(shape, obj, ...)`` with nearest points (``distance`` [m] > 0, what it returned).

    python-fcl keeps neither the argument order of the nearest points for shape-mesh pairs nor,
    for a sphere against a mesh, their frame (each comes in its own object's frame): of the
    readings (either order, each point as given or mapped from its object's frame), this takes the
    one whose object point lies on the object (a point probe there is at distance ~0) and whose
    shape point is ``distance`` from it.
    """
    def frames(p: np.ndarray, o: fcl.CollisionObject) -> tuple[np.ndarray, np.ndarray]:
        return p, o.getRotation() @ p + o.getTranslation()

    a, b = (np.asarray(p, float) for p in result.nearest_points)
    best, best_error = (a, b), np.inf
    for p_object_read, p_shape_read in ((b, a), (a, b)):
        for p_object in frames(p_object_read, obj):
            _PROBE.setTranslation(p_object)
            off_object = fcl.distance(_PROBE, obj, fcl.DistanceRequest(), fcl.DistanceResult())
            for p_shape in frames(p_shape_read, shape):
                error = abs(off_object) + abs(float(np.linalg.norm(p_shape - p_object)) - distance)
                if error < best_error:
                    best, best_error = (p_shape, p_object), error
    return best
