"""Visual meshes: every usual format loads (COLLADA too), they load only when drawn, and one that
cannot be read is drawn with the collision geometry, with one warning, without stopping a plan."""

import logging

import numpy as np
import pybullet
import pytest
import trimesh
import yaml

from graspplan.cli import main
from graspplan.robot import load_robot, registry
from graspplan.robot.geometry import load_mesh
from graspplan.robot.registry import ROBOTS_DIR

REPO = ROBOTS_DIR.parents[1]


@pytest.mark.parametrize("ext", ["stl", "STL", "obj", "ply", "off", "glb", "dae", "DAE"])
def test_every_usual_mesh_format_loads(tmp_path, ext):
    box = trimesh.creation.box((0.1, 0.2, 0.3))
    box.export(tmp_path / f"box.{ext}", file_type=ext.lower())
    mesh = load_mesh(tmp_path / f"box.{ext}", np.array([2.0, 1.0, 1.0]))
    np.testing.assert_allclose(mesh.bounds, [[-0.1, -0.1, -0.15], [0.1, 0.1, 0.15]], atol=1e-6)


def test_a_collada_file_in_millimetres_has_the_size_pybullet_gives_it(tmp_path):
    box = trimesh.creation.box((100.0, 200.0, 300.0))  # mm
    text = box.export(file_type="dae").decode()
    (tmp_path / "mm.dae").write_text(text.replace("<asset>", '<asset><unit name="millimeter" meter="0.001"/>', 1))
    (tmp_path / "mm.urdf").write_text('<robot name="mm"><link name="a"><collision><geometry>'
                                      '<mesh filename="mm.dae"/></geometry></collision></link></robot>')
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(tmp_path / "mm.urdf"), physicsClientId=client)
        lo, hi = pybullet.getAABB(body, -1, physicsClientId=client)
    finally:
        pybullet.disconnect(client)
    margin = 0.002  # pybullet pads its boxes by its collision margin
    np.testing.assert_allclose(load_mesh(tmp_path / "mm.dae", np.ones(3)).bounds, [np.add(lo, margin),
                                                                                  np.subtract(hi, margin)], atol=1e-6)


def test_the_ur5_collada_visuals_agree_with_its_collision_meshes():
    """example-robot-data's UR5 draws COLLADA files and collides with STL ones of the same links."""
    robot = load_robot("ur5_barrett")
    dae = [s for s in robot.visual_shapes if s.mesh_path is not None and s.mesh_path.suffix == ".dae"]
    assert len(dae) == 7  # base, shoulder, upper arm, forearm, three wrists
    hulls = {s.link: s.mesh for s in robot.collision_shapes}
    for shape in dae:
        assert len(shape.mesh.vertices) > 1000
        np.testing.assert_allclose(shape.mesh.bounds, hulls[shape.link].bounds, atol=3e-3)


@pytest.fixture(scope="module")
def broken_palm_visual(tmp_path_factory):
    """panda_barrett with its palm drawn from a file that is not COLLADA (one folder for the module,
    so the robot's collision matrix is computed once)."""
    tmp_path = tmp_path_factory.mktemp("broken_visual")
    (tmp_path / "palm.dae").write_text("this is not a COLLADA file")
    urdf = (ROBOTS_DIR / "barrett_hand.urdf").read_text().replace(
        '<geometry><cylinder radius="0.0425" length="0.07"/></geometry>',
        '<geometry><mesh filename="palm.dae"/></geometry>', 1)  # the first one is the palm's visual
    (tmp_path / "hand.urdf").write_text(urdf)
    spec = yaml.safe_load((ROBOTS_DIR / "panda_barrett.yaml").read_text())
    spec["name"] = "panda_broken_visual"
    spec["mount"]["hand_urdf"] = {"file": "hand.urdf"}
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_an_unreadable_visual_mesh_is_drawn_with_the_collision_geometry(broken_palm_visual, caplog):
    robot = load_robot(broken_palm_visual)
    with caplog.at_level(logging.WARNING, logger="graspplan.robot.model"):
        shapes = robot.visual_shapes
        again = robot.visual_shapes
    assert again is shapes
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "bh_palm" in warnings[0].getMessage() and "palm.dae" in warnings[0].getMessage()
    palm_visuals = [s for s in shapes if s.link == "bh_palm"]
    palm_collisions = [s for s in robot.collision_shapes if s.link == "bh_palm"]
    assert len(palm_visuals) == len(palm_collisions) == 1
    np.testing.assert_array_equal(palm_visuals[0].mesh.vertices, palm_collisions[0].mesh.vertices)
    np.testing.assert_array_equal(palm_visuals[0].T_link_visual, palm_collisions[0].T_link_shape)
    # every other link keeps its own visuals
    assert len(shapes) == len(load_robot("panda_barrett").visual_shapes)


def test_a_plan_with_an_unreadable_visual_mesh_runs_and_replays(broken_palm_visual, tmp_path, capsys, caplog):
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "extends": str(REPO / "configs" / "base.yaml"), "scene": str(REPO / "tests" / "experiment" / "box_on_table.yaml"),
        "robot": str(broken_palm_visual), "seed": 1,
        "planner": {"preshape": "spherical", "grasp_rrt": {"max_iterations": 2000}},
        "time_limit": 300.0, "outputs": {"replay": True, "validate": False}}))
    registry._load_robot.cache_clear()  # a fresh model, whose visuals nobody has read yet
    with caplog.at_level(logging.WARNING, logger="graspplan.robot.model"):
        # without a replay nothing draws the robot: its visual meshes are not even read
        assert main(["run", str(config), "--out", str(tmp_path / "plain"), "--no-replay"]) == 0
        assert not caplog.records
        assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 0
    assert "solved" in capsys.readouterr().out
    assert (tmp_path / "out" / "replay.html").stat().st_size > 10_000
    assert len(caplog.records) == 1 and "bh_palm" in caplog.records[0].getMessage()
