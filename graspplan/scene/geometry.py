"""fcl geometry of scene objects, and how deep two objects overlap."""

from __future__ import annotations

import fcl
import numpy as np
import trimesh

from graspplan.robot.geometry import LinkShape, fcl_geometry, fcl_transform
from graspplan.scene.objects import SceneObject

_OVERLAP_SAMPLES = 600
# pybullet (the physics verdict's default engine) simulates a mesh as convex hulls grown by this
# collision margin [m] (primitives exactly): a mesh nearer an obstacle than this starts inside it
# there, by as much as it is nearer (measured: a mesh resting exactly on its support reads 0.998 to
# 1.001 mm deep, at the verdict's 1 mm tolerance).
MESH_COLLISION_MARGIN_M = 1e-3


def object_shape(obj: SceneObject) -> tuple[str, tuple[float, ...]]:
    """How an object is modelled for collision: (kind, params).

    kind is the primitive's kind, "convex" for a convex mesh (a solid), or "mesh" for any other
    mesh (a BVH surface). fcl and the pybullet mirror both follow this.
    """
    if obj.primitive is not None:
        return obj.primitive.kind, obj.primitive.params
    return ("convex" if obj.mesh.is_convex else "mesh"), ()


def fcl_object_geometry(obj: SceneObject) -> fcl.CollisionGeometry:
    """The object's fcl geometry in its frame: primitives and convex meshes as the robot's shapes
    are (:func:`graspplan.robot.geometry.fcl_geometry`), other meshes as a BVH."""
    kind, params = object_shape(obj)
    if kind == "mesh":
        return bvh_from_mesh(obj.mesh)
    return fcl_geometry(LinkShape(obj.name, -1, kind, params, obj.mesh, np.eye(4)))


def placed_fcl_object(obj: SceneObject) -> fcl.CollisionObject:
    """The object's fcl geometry placed at its pose."""
    return fcl.CollisionObject(fcl_object_geometry(obj), fcl_transform(obj.T_world_obj))


def distance(a: fcl.CollisionObject, b: fcl.CollisionObject) -> float:
    """Distance [m] between two placed fcl objects (0 when they touch or overlap)."""
    if fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()):
        return 0.0
    return float(fcl.distance(a, b, fcl.DistanceRequest(), fcl.DistanceResult()))


def bvh_from_mesh(mesh: trimesh.Trimesh) -> fcl.BVHModel:
    """An fcl OBBRSS BVH over a triangle mesh (in the mesh's frame)."""
    bvh = fcl.BVHModel()
    bvh.beginModel(len(mesh.vertices), len(mesh.faces))
    bvh.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int32))
    bvh.endModel()
    return bvh


def _surface_points(obj: SceneObject, rng: np.random.Generator) -> np.ndarray:
    """Vertices plus surface samples of the object, in world coordinates, shape (k, 3)."""
    samples, _ = trimesh.sample.sample_surface(obj.mesh, _OVERLAP_SAMPLES, seed=rng)
    p_obj = np.vstack([obj.mesh.vertices, samples])
    return p_obj @ obj.T_world_obj[:3, :3].T + obj.T_world_obj[:3, 3]


def _depth_of_points_in(points_world: np.ndarray, obj: SceneObject) -> float:
    T_obj_world = np.linalg.inv(obj.T_world_obj)
    p_obj = points_world @ T_obj_world[:3, :3].T + T_obj_world[:3, 3]
    inside = obj.mesh.contains(p_obj)
    if not inside.any():
        return 0.0
    # trimesh's signed distance is positive inside the mesh
    return float(np.max(trimesh.proximity.signed_distance(obj.mesh, p_obj[inside])))


def penetration_depth(a: SceneObject, b: SceneObject) -> float:
    """How deep two objects overlap [m], 0 when they are apart or only touch.

    fcl decides whether they touch at all; the depth is the deepest surface point (vertex or
    sample) of either object inside the other, a lower bound of the true penetration depth that is
    exact for the usual case of one object sunk into another.
    """
    if not fcl.collide(placed_fcl_object(a), placed_fcl_object(b), fcl.CollisionRequest(), fcl.CollisionResult()):
        return 0.0
    rng = np.random.default_rng(0)  # fixed: a scene must load the same way every time
    return max(
        _depth_of_points_in(_surface_points(a, rng), b),
        _depth_of_points_in(_surface_points(b, rng), a),
    )
