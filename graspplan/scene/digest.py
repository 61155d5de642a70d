"""Content hashes of what a plan was made in: the scene's geometry and the robot's description.

A plan file records both (:mod:`graspplan.experiment.outputs`); reading it back recomputes them from
the files it names, so a plan is never replayed or validated in another or a changed scene, or
with a changed robot. The hashes are over content, not file bytes: a comment or a reformatted
scene file keeps its hash, a moved object or a new mesh scale does not. Likewise a robot's hash
covers the files its URDF names by their content, not by where they are installed: a plan made
with one installation (a venv's pybullet_data) validates with another of the same robot.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
from pathlib import Path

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


_URDF_FILENAME = re.compile(rb'filename="([^"]*)"')


@functools.lru_cache(maxsize=256)
def _file_digest(path: Path, mtime_ns: int, size: int) -> str:  # keyed by the stat: re-read when it changes
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _urdf_by_content(urdf_path: Path) -> bytes:
    """The URDF's bytes with each ``filename="..."`` (a mesh) replaced by its file's SHA-256; a name
    that is not a readable file (e.g. ``package://``) stays as written."""
    base = urdf_path.parent

    def by_content(match: re.Match) -> bytes:
        ref = Path(match.group(1).decode())
        ref = ref if ref.is_absolute() else base / ref
        try:
            stat = ref.stat()
            digest = _file_digest(ref.resolve(), stat.st_mtime_ns, stat.st_size)
        except OSError:
            return match.group(0)
        return b'filename="sha256:' + digest.encode() + b'"'

    return _URDF_FILENAME.sub(by_content, urdf_path.read_bytes())


def robot_digest(robot) -> str:
    """SHA-256 over the robot's spec file (bytes) and its (assembled) URDF, the meshes it names
    counted by content (see the module docstring)."""
    h = hashlib.sha256()
    for data in (Path(robot.spec_path).read_bytes(), _urdf_by_content(Path(robot.urdf_path))):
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
