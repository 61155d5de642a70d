"""Content hashes of what a plan was made in: the scene's geometry and the robot's description.

A plan file records both (:mod:`graspplan.experiment.outputs`); reading it back recomputes them from
the files it names, so a plan is never replayed or validated in another or a changed scene, or
with a changed robot. The hashes are over content, not file bytes: a comment or a reformatted
scene file keeps its hash, a moved object or a new mesh scale does not.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import trimesh


def mesh_digest(mesh: trimesh.Trimesh) -> str:
    """SHA-256 of a mesh's vertices (float64) and faces (int64), in the object frame [m]."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype="<i8").tobytes())
    return h.hexdigest()


def _floats(values) -> list[float]:
    return np.asarray(values, dtype=float).ravel().tolist()


def robot_digest(robot) -> str:
    """SHA-256 over the robot's spec file and its (assembled) URDF, as bytes."""
    h = hashlib.sha256()
    for path in (robot.spec_path, robot.urdf_path):
        data = open(path, "rb").read()
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def scene_digest(scene) -> str:
    """SHA-256 over a loaded scene's content: its name, the robot's base pose and start
    configuration, and every object's name, geometry (mesh digest, primitive), pose, mass and
    friction coefficients."""
    objects = [
        {"name": obj.name, "mesh": mesh_digest(obj.mesh), "primitive": None if obj.primitive is None else
         [obj.primitive.kind, list(obj.primitive.params)], "T_world_obj": _floats(obj.T_world_obj),
         "mass": obj.mass, "friction": obj.friction, "torsional_friction": obj.torsional_friction}
        for obj in (scene.target, *scene.obstacles)
    ]
    content = {"name": scene.name, "T_world_base": _floats(scene.robot.T_world_base),
               "q_start": _floats(scene.q_start), "objects": objects}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()
