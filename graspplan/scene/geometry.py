"""fcl geometry of scene objects, and how deep two objects overlap."""

from __future__ import annotations

import fcl
import numpy as np
import trimesh

from graspplan.robot.geometry import fcl_transform
from graspplan.scene.objects import SceneObject

_OVERLAP_SAMPLES = 600


def fcl_object_geometry(obj: SceneObject) -> fcl.CollisionGeometry:
    """The object's fcl geometry: the exact primitive if it is one, else a BVH over its mesh."""
    if obj.primitive is not None:
        kind, p = obj.primitive.kind, obj.primitive.params
        if kind == "box":
            return fcl.Box(*p)
        if kind == "sphere":
            return fcl.Sphere(p[0])
        if kind == "cylinder":
            return fcl.Cylinder(p[0], p[1])
        return fcl.Capsule(p[0], p[1])
    return bvh_from_mesh(obj.mesh)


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
    if not fcl.collide(
        fcl.CollisionObject(fcl_object_geometry(a), fcl_transform(a.T_world_obj)),
        fcl.CollisionObject(fcl_object_geometry(b), fcl_transform(b.T_world_obj)),
        fcl.CollisionRequest(),
        fcl.CollisionResult(),
    ):
        return 0.0
    rng = np.random.default_rng(0)  # fixed: a scene must load the same way every time
    return max(
        _depth_of_points_in(_surface_points(a, rng), b),
        _depth_of_points_in(_surface_points(b, rng), a),
    )
