import logging

import numpy as np
import pytest
import yaml

import graspplan
from graspplan.errors import ConfigError, RobotError, SceneError

MINIMAL = {
    "name": "mini",
    "robot": "panda_gripper",
    "target": {
        "name": "cube",
        "primitive": {"type": "box", "extents": [0.05, 0.05, 0.05]},
        "pose": {"xyz": [0.5, 0.0, 0.026]},
        "mass": 0.1,
    },
    "obstacles": [
        {"name": "table", "primitive": {"type": "box", "extents": [0.6, 0.8, 0.04]}, "pose": {"xyz": [0.6, 0.0, -0.02]}}
    ],
}


def _robot_spec(name):
    from graspplan.robot.registry import spec_path_of

    return spec_path_of(name)


def _write(tmp_path, data, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _variant(**changes):
    data = yaml.safe_load(yaml.safe_dump(MINIMAL))  # deep copy
    for dotted, value in changes.items():
        node = data
        *parents, leaf = dotted.split(".")
        for key in parents:
            node = node[int(key)] if key.isdigit() else node[key]
        node[leaf] = value
    return data


def test_shipped_scene_loads_with_a_graspable_target(shipped_scene, scene_name, robot_name):
    scene = shipped_scene(scene_name, robot_name)
    assert scene.name == scene_name and scene.path.name == f"{scene_name}.yaml"
    assert scene.robot.name == robot_name
    assert scene.hand is scene.robot.hand
    size = np.sort(scene.target.mesh.extents)
    assert 0.05 <= size[1] <= 0.08, "the target must be 5-8 cm across its second-largest extent"
    assert scene.target.mass > 0
    assert not scene.collision.in_collision(scene.q_start)
    reach = np.linalg.norm(scene.target.T_world_obj[:3, 3] - scene.robot.T_world_base[:3, 3])
    assert reach < 0.8  # the Panda reaches about 0.85 m


def test_tabletop_has_four_or_more_objects_around_the_target(tabletop):
    scene = tabletop
    p_target = scene.target.T_world_obj[:3, 3]
    near = [o for o in scene.obstacles if o.name != "table" and np.linalg.norm(o.T_world_obj[:3, 3] - p_target) < 0.25]
    assert len(near) >= 4


def test_shelf_target_is_inside_a_compartment(shipped_scene):
    scene = shipped_scene("shelf", "panda_gripper")
    lo, hi = scene.target.mesh_world.bounds
    boards = {o.name: o.mesh_world.bounds for o in scene.obstacles if o.name.startswith("board")}
    assert boards["board_low"][1][2] <= lo[2] and hi[2] <= boards["board_middle"][0][2]


def test_robot_argument_overrides_the_file(tmp_path):
    path = _write(tmp_path, _variant(robot="no_such_robot"))
    scene = graspplan.load_scene(path, robot="panda_gripper")
    assert scene.robot.name == "panda_gripper"


def test_base_pose_places_the_robot(tmp_path):
    path = _write(tmp_path, _variant(base={"xyz": [-0.1, 0.2, 0.0], "rpy": [0.0, 0.0, 0.5]}))
    scene = graspplan.load_scene(path)
    np.testing.assert_allclose(scene.robot.T_world_base[:3, 3], [-0.1, 0.2, 0.0])


def test_unknown_robot_names_file_field_and_choices(tmp_path):
    path = _write(tmp_path, _variant(robot="ur5_magic"))
    with pytest.raises(RobotError, match=r"scene\.yaml: robot: unknown robot 'ur5_magic'; available robots: .*panda_gripper"):
        graspplan.load_scene(path)


def test_missing_urdf_names_scene_robot_spec_and_field(tmp_path):
    spec = yaml.safe_load(_robot_spec("panda_gripper").read_text())
    spec["urdf"] = {"file": "missing/panda.urdf"}
    robot_path = tmp_path / "my_panda.yaml"
    robot_path.write_text(yaml.safe_dump(spec))
    path = _write(tmp_path, _variant(robot=str(robot_path)))
    with pytest.raises(RobotError, match=r"scene\.yaml: robot: .*my_panda\.yaml: urdf.*panda\.urdf"):
        graspplan.load_scene(path)


def test_unknown_key_names_file_and_key_path(tmp_path):
    data = _variant()
    data["obstacles"][0]["colour"] = "red"
    with pytest.raises(ConfigError, match=r"scene\.yaml: obstacles\[0\]\.colour: unknown key"):
        graspplan.load_scene(_write(tmp_path, data))


def test_wrong_type_names_key_path(tmp_path):
    path = _write(tmp_path, _variant(**{"target.mass": "heavy"}))
    with pytest.raises(ConfigError, match=r"scene\.yaml: target\.mass: Input should be a valid number"):
        graspplan.load_scene(path)


def test_target_without_geometry_is_rejected(tmp_path):
    data = _variant()
    del data["target"]["primitive"]
    with pytest.raises(ConfigError, match=r"scene\.yaml: target: .*exactly one of 'mesh' or 'primitive'"):
        graspplan.load_scene(_write(tmp_path, data))


def test_missing_target_mesh_names_the_field(tmp_path):
    data = _variant()
    data["target"] = {"name": "ghost", "mesh": {"path": "ghost.obj"}, "mass": 0.1, "pose": {"xyz": [0.5, 0, 0.1]}}
    with pytest.raises(SceneError, match=r"scene\.yaml: target\.mesh\.path: mesh file .*ghost\.obj not found"):
        graspplan.load_scene(_write(tmp_path, data))


def test_object_inside_the_table_names_both(tmp_path):
    path = _write(tmp_path, _variant(**{"target.pose": {"xyz": [0.5, 0.0, 0.0]}}))  # half sunk in
    with pytest.raises(SceneError, match=r"scene\.yaml: target: object 'cube' starts inside 'table' \(obstacles\[0\]\) by 2[0-9]\.\d mm"):
        graspplan.load_scene(path)


def test_object_inside_another_obstacle_names_both(tmp_path):
    data = _variant()
    data["obstacles"].append(
        {"name": "ball", "mesh": {"path": "pybullet_data:soccerball.obj", "scale": 0.06}, "pose": {"xyz": [0.52, 0.0, 0.05]}}
    )
    with pytest.raises(SceneError, match=r"target: object 'cube' starts inside 'ball' \(obstacles\[1\]\)"):
        graspplan.load_scene(_write(tmp_path, data))


def _shelf(board_width: float) -> dict:
    """A cube on the lower board of a shelf whose walls (2 cm thick, inner faces at y = -/+0.3 m)
    hold boards ``board_width`` wide: wider than 0.6 m, the boards run into the walls."""
    def box(name, extents, xyz):
        return {"name": name, "primitive": {"type": "box", "extents": extents}, "pose": {"xyz": xyz}}

    data = _variant(**{"target.pose": {"xyz": [0.6, 0.0, 0.225]}})
    data["obstacles"] = [
        box("board_low", [0.3, board_width, 0.02], [0.65, 0.0, 0.19]),
        box("board_high", [0.3, board_width, 0.02], [0.65, 0.0, 0.6]),
        box("wall_left", [0.3, 0.02, 1.0], [0.65, 0.31, 0.5]),
        box("wall_right", [0.3, 0.02, 1.0], [0.65, -0.31, 0.5]),
    ]
    return data


def test_obstacles_may_overlap_each_other(tmp_path, caplog):
    # Boards 0.62 m wide reach 10 mm into each 20 mm wall: a shelf built the usual way.
    with caplog.at_level("DEBUG", logger="graspplan.scene.scene"):
        scene = graspplan.load_scene(_write(tmp_path, _shelf(board_width=0.62)))
    assert [o.name for o in scene.obstacles] == ["board_low", "board_high", "wall_left", "wall_right"]
    overlaps = [r for r in caplog.records if "overlap" in r.getMessage()]
    assert all(r.levelname == "DEBUG" for r in overlaps)
    # each board enters each wall by 10 mm (a board corner 10 mm inside a 20 mm wall)
    pairs = {tuple(sorted(r.args[1:3])) for r in overlaps}
    assert pairs == {("board_low", "wall_left"), ("board_low", "wall_right"),
                     ("board_high", "wall_left"), ("board_high", "wall_right")}
    assert all(r.args[3] == pytest.approx(10.0, abs=0.05) for r in overlaps)


def test_obstacle_overlaps_log_nothing_above_debug_level(tmp_path, caplog):
    with caplog.at_level("INFO", logger="graspplan.scene.scene"):
        graspplan.load_scene(_write(tmp_path, _shelf(board_width=0.62)))
    assert not [r for r in caplog.records if "overlap" in r.getMessage()]


def test_a_target_overlapping_a_shelf_wall_is_refused_with_the_depth(tmp_path):
    data = _shelf(board_width=0.62)
    data["target"]["pose"]["xyz"] = [0.6, 0.285, 0.225]  # the 5 cm cube's side 10 mm into wall_left
    with pytest.raises(SceneError, match=r"scene\.yaml: target: object 'cube' starts inside 'wall_left' "
                                         r"\(obstacles\[2\]\) by 10\.0 mm"):
        graspplan.load_scene(_write(tmp_path, data))


def test_resting_contact_is_allowed(tmp_path):
    path = _write(tmp_path, _variant(**{"target.pose": {"xyz": [0.5, 0.0, 0.025]}}))  # exactly on the top
    assert graspplan.load_scene(path).target.name == "cube"


def test_q_start_of_the_wrong_length_names_the_field(tmp_path):
    path = _write(tmp_path, _variant(q_start=[0.0, 0.1]))
    with pytest.raises(SceneError, match=r"scene\.yaml: q_start: expected 9 joint values"):
        graspplan.load_scene(path)


def test_duplicate_names_are_rejected(tmp_path):
    data = _variant()
    data["obstacles"][0]["name"] = "cube"
    with pytest.raises(ConfigError, match=r"repeated: cube"):
        graspplan.load_scene(_write(tmp_path, data))


def test_shipped_files_are_the_ones_tested(scenes_dir):
    assert sorted(p.stem for p in scenes_dir.glob("*.yaml")) == sorted(["narrow_bin", "shelf", "tabletop_clutter"])


APPROACH = {"tabletop_clutter": [0.0, 0.0, -1.0], "shelf": [1.0, 0.0, 0.0], "narrow_bin": [0.0, 0.0, -1.0]}


def _tcp_pose_before(p_world, approach, standoff):
    """Tool pose with its z axis along ``approach``, ``standoff`` metres before point p_world."""
    z = np.asarray(approach, dtype=float)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = np.asarray(p_world) - standoff * z
    return T


def test_target_is_reachable_collision_free(shipped_scene, scene_name, robot_name):
    """A pre-grasp 10 cm before the target's centre (from above, or from the shelf's open front)
    has a collision-free IK solution with the hand open: the scene can be planned in."""
    scene = shipped_scene(scene_name, robot_name)
    robot, world = scene.robot, scene.collision
    centre = scene.target.mesh_world.bounds.mean(axis=0)
    T = _tcp_pose_before(centre, APPROACH[scene_name], 0.10)
    q = robot.ik(
        T,
        rng=np.random.default_rng(0),
        q_hand=scene.hand.expand(scene.hand.preshapes["open"]),
        is_valid=lambda q: not world.in_collision(q),
    )
    from graspplan.scene.pybullet_mirror import PybulletMirror

    with PybulletMirror(world) as mirror:  # collision-free by pybullet's judgement too, not only fcl's
        assert not mirror.in_collision(q)
    np.testing.assert_allclose(robot.tool_pose(q)[:3, 3], T[:3, 3], atol=1e-3)


@pytest.mark.parametrize("z, warns", [(0.0, True), (0.0005, True), (0.001, False)])
def test_a_mesh_target_nearer_its_support_than_pybullets_margin_is_warned_about(tmp_path, caplog, z, warns):
    # The shipped mug stands 1 mm above its table (its mesh's lowest point at the pose's z).
    mug = {"name": "mug", "mesh": {"path": "pybullet_data:objects/mug_col.obj", "scale": 0.75},
           "pose": {"xyz": [0.5, 0.0, z]}, "mass": 0.25}
    path = _write(tmp_path, _variant(target=mug))
    with caplog.at_level(logging.WARNING, logger="graspplan.scene.scene"):
        graspplan.load_scene(path)
    warned = [r.getMessage() for r in caplog.records if "collision margin" in r.getMessage()]
    assert bool(warned) == warns
    if warns:
        assert "scene.yaml" in warned[0] and "'table' (obstacles[0])" in warned[0]
        assert f"starts {z * 1000:.2f} mm from" in warned[0]


def test_a_primitive_target_resting_on_its_support_is_not_warned_about(tmp_path, caplog):
    path = _write(tmp_path, _variant(**{"target.pose": {"xyz": [0.5, 0.0, 0.025]}}))  # the cube on the table
    with caplog.at_level(logging.WARNING, logger="graspplan.scene.scene"):
        graspplan.load_scene(path)
    assert "collision margin" not in caplog.text
