"""The plane a scene's target rests on, and the geometry a loaded target has (the simulated one)."""

import numpy as np
import pytest
import yaml

import graspplan
from graspplan.geometry import convex_parts

CUBE_SCENE = {
    "name": "cube_on_table",
    "robot": "panda_gripper",
    "target": {"name": "cube", "primitive": {"type": "box", "extents": [0.05, 0.05, 0.05]},
               "pose": {"xyz": [0.5, 0.0, 0.026], "rpy": [0.3, 0.0, 0.0]}, "mass": 0.1},
    "obstacles": [{"name": "table", "primitive": {"type": "box", "extents": [0.6, 0.8, 0.04]},
                   "pose": {"xyz": [0.6, 0.0, -0.02]}}],
}


def _world_plane(scene):
    return scene.target.support.transformed(scene.target.T_world_obj)


@pytest.mark.parametrize("name, top", [("tabletop_clutter", 0.0), ("shelf", 0.20), ("narrow_bin", 0.01)])
def test_a_shipped_target_rests_on_the_top_of_its_support(shipped_scene, name, top):
    scene = shipped_scene(name, "panda_gripper")
    plane = _world_plane(scene)
    assert np.allclose(plane.normal, [0.0, 0.0, 1.0])
    assert plane.offset == pytest.approx(top, abs=2e-3)  # the table's, board's or bin floor's top
    # the plane is the target's lowest point: nothing of the target lies below it
    heights = scene.target.support.height(scene.target.mesh.vertices)
    assert heights.min() == pytest.approx(0.0, abs=1e-9)


def test_a_turned_target_has_its_support_in_its_own_frame(tmp_path):
    data = yaml.safe_load(yaml.safe_dump(CUBE_SCENE))
    # a cube turned 0.3 rad about x rests on an edge: raise it so that edge touches the table
    half = float(0.025 * (np.cos(0.3) + np.sin(0.3)))
    data["target"]["pose"]["xyz"][2] = half + 5e-4
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    scene = graspplan.load_scene(path)
    support = scene.target.support
    R = scene.target.T_world_obj[:3, :3]
    assert np.allclose(support.normal, R.T @ [0.0, 0.0, 1.0])
    assert _world_plane(scene).offset == pytest.approx(5e-4, abs=1e-9)


def test_a_target_with_nothing_under_it_has_no_support(tmp_path):
    data = yaml.safe_load(yaml.safe_dump(CUBE_SCENE))
    data["target"]["pose"]["xyz"][2] = 0.05  # 2.5 cm above the table
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    assert graspplan.load_scene(path).target.support is None


def test_a_mesh_target_has_the_geometry_physics_simulates(shipped_scene):
    scene = shipped_scene("tabletop_clutter", "panda_gripper")
    from graspplan.scene.objects import load_mesh
    from graspplan.scene.schema import MeshSpec

    original, _ = load_mesh(MeshSpec(path="pybullet_data:objects/mug_col.obj", scale=0.75))
    parts = convex_parts(original)  # what the physics worlds build from the file's mesh
    assert scene.target.mesh.volume == pytest.approx(sum(p.volume for p in parts))
    assert len(scene.target.mesh.split(only_watertight=False)) == len(parts)
    # the centre of mass stays the file mesh's (uniform density)
    assert np.allclose(scene.target.center_of_mass, original.center_mass)


def test_the_support_runs_along_the_edges_of_the_box_under_the_target(tmp_path):
    data = yaml.safe_load(yaml.safe_dump(CUBE_SCENE))
    data["target"]["pose"] = {"xyz": [0.5, 0.0, 0.0255], "rpy": [0.0, 0.0, 0.7]}
    data["obstacles"][0]["pose"]["rpy"] = [0.0, 0.0, -0.4]  # the table turned: its edges too
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    scene = graspplan.load_scene(path)
    side_world = scene.target.T_world_obj[:3, :3] @ scene.target.support.side
    assert np.allclose(side_world, [np.cos(-0.4), np.sin(-0.4), 0.0])
    # in the cube's frame (turned 0.7 rad): the table's edge 1.1 rad from the cube's x axis
    assert np.allclose(scene.target.support.side, [np.cos(-1.1), np.sin(-1.1), 0.0])
