"""Shared fixtures of the grasp-database tests: small meshes, lean synthesis, one small database.

The meshes are primitives the Panda gripper closes on easily (cylinders and capsules 3.6 to 4.4 cm
wide, boxes), written as STL files; synthesis evaluates a handful of hypotheses per object so a
whole database builds in seconds of CPU time.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from graspplan.grasps import SynthesisParams

HAND = "panda_gripper"
FAST = SynthesisParams(n_normal=8, box_step=None, n_rolls=2, standoffs=[0.0], preshapes=["wide"])


def test_meshes() -> dict[str, trimesh.Trimesh]:
    """Eight small objects (object frame [m]), by file stem."""
    return {
        "cyl_a": trimesh.creation.cylinder(radius=0.022, height=0.09, sections=20),
        "cyl_b": trimesh.creation.cylinder(radius=0.018, height=0.06, sections=20),
        "cyl_c": trimesh.creation.cylinder(radius=0.020, height=0.12, sections=20),
        "caps_a": trimesh.creation.capsule(radius=0.02, height=0.06, count=[10, 10]),
        "caps_b": trimesh.creation.capsule(radius=0.018, height=0.04, count=[10, 10]),
        "box_a": trimesh.creation.box(extents=(0.05, 0.05, 0.10)),
        "box_b": trimesh.creation.box(extents=(0.03, 0.07, 0.07)),
        "cone": trimesh.creation.cone(radius=0.025, height=0.07, sections=20),
    }


test_meshes.__test__ = False  # a helper, not a test


def write_meshes(folder, names=None) -> list:
    """Write the meshes ``names`` (default all) to ``folder`` as STL; returns their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, mesh in test_meshes().items():
        if names is None or name in names:
            path = folder / f"{name}.stl"
            mesh.export(path)
            paths.append(path)
    return paths


@pytest.fixture(scope="session")
def mesh_folder(tmp_path_factory):
    """A folder with every test mesh as an STL file."""
    folder = tmp_path_factory.mktemp("meshes")
    write_meshes(folder)
    return folder


@pytest.fixture(scope="session")
def small_db(tmp_path_factory, mesh_folder):
    """A database of the test meshes but the cone (kept out as a query) for the gripper, built in
    this process."""
    from graspplan.db import build_database, folder_sources

    path = tmp_path_factory.mktemp("db") / "small.db"
    sources = [s for s in folder_sources(mesh_folder) if not s.source.endswith("cone.stl")]
    summary = build_database(path, sources, [HAND], FAST, engine="pool", workers=1)
    assert summary.built == len(sources) and not summary.errors
    return path


def random_transform(rng: np.random.Generator) -> np.ndarray:
    """A random rigid motion (4, 4): uniform rotation, translation within 0.5 m."""
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
    T[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    return T
