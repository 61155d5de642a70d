"""load_robot and bad input: unknown robots, missing files, bad specs and URDFs name file and field."""

import re
from pathlib import Path

import pybullet
import pytest
import yaml

from graspplan.errors import RobotError
from graspplan.robot import available_robots, load_robot
from graspplan.robot.registry import ROBOTS_DIR
from graspplan.robot.urdf import parse_urdf

GRIPPER_SPEC = yaml.safe_load((ROBOTS_DIR / "panda_gripper.yaml").read_text())
BARRETT_SPEC = yaml.safe_load((ROBOTS_DIR / "panda_barrett.yaml").read_text())


def write_spec(tmp_path: Path, spec: dict, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(spec))
    return path


def test_registered_robots_and_unknown_name():
    assert {"panda_gripper", "panda_barrett", "panda_allegro"} <= set(available_robots())
    with pytest.raises(RobotError, match=r"unknown robot 'ur5'; available robots: .*panda_barrett.*panda_gripper"):
        load_robot("ur5")


def test_loads_are_cached_per_base_pose(panda_gripper):
    import numpy as np

    assert load_robot("panda_gripper") is panda_gripper
    T = np.eye(4)
    T[0, 3] = 1.0
    moved = load_robot("panda_gripper", T_world_base=T)
    assert moved is not panda_gripper and moved.link_transforms(moved.q_home)[3, 0, 3] > 0.5
    with pytest.raises(ValueError):
        panda_gripper.q_home[0] = 1.0  # shared, so read-only


def test_assembled_urdf_loads_in_pybullet(panda_barrett):
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(panda_barrett.urdf_path), physicsClientId=client)
        names = {pybullet.getJointInfo(body, i, physicsClientId=client)[1].decode()
                 for i in range(pybullet.getNumJoints(body, physicsClientId=client))}
    finally:
        pybullet.disconnect(client)
    assert set(panda_barrett.joint_names) <= names
    assert "panda_finger_joint1" not in names  # the Panda gripper was removed
    text = panda_barrett.urdf_path.read_text()
    assert "package://" not in text  # mesh paths are absolute


def test_spec_with_unknown_key(tmp_path):
    path = write_spec(tmp_path, {**GRIPPER_SPEC, "colour": "red"})
    with pytest.raises(RobotError, match=r"robot.yaml: colour: unknown key"):
        load_robot(path)


def test_spec_with_wrong_type(tmp_path):
    path = write_spec(tmp_path, {**GRIPPER_SPEC, "arm_home": "home"})
    with pytest.raises(RobotError, match=r"robot.yaml: arm_home: "):
        load_robot(path)


def test_spec_with_missing_urdf(tmp_path):
    path = write_spec(tmp_path, {**GRIPPER_SPEC, "urdf": {"file": "nowhere.urdf"}})
    with pytest.raises(RobotError, match=r"robot.yaml: urdf: URDF file not found: .*nowhere.urdf"):
        load_robot(path)


def test_spec_with_unknown_joint(tmp_path):
    spec = {**GRIPPER_SPEC, "arm_joints": GRIPPER_SPEC["arm_joints"][:6] + ["panda_joint9"]}
    with pytest.raises(RobotError, match=r"robot.yaml: arm_joints\[6\]: 'panda_joint9' is not a movable joint"):
        load_robot(write_spec(tmp_path, spec))


def test_spec_with_missing_acceleration_limit(tmp_path):
    limits = dict(GRIPPER_SPEC["acceleration_limits"])
    del limits["panda_joint3"]
    with pytest.raises(RobotError, match=r"acceleration_limits: .*missing \['panda_joint3'\]"):
        load_robot(write_spec(tmp_path, {**GRIPPER_SPEC, "acceleration_limits": limits}))


def test_spec_with_bad_hand(tmp_path):
    hand = {**GRIPPER_SPEC["hand"], "preshapes": {"open": [0.04], "wide": [0.04], "pinch": [0.5]}}
    with pytest.raises(RobotError, match=r"hand.preshapes.pinch: expected 1 values \(opening\) within"):
        load_robot(write_spec(tmp_path, {**GRIPPER_SPEC, "hand": hand}))
    finger = {"name": "left", "links": ["panda_link3"], "closing": {"opening": -1.0}}
    hand = {**GRIPPER_SPEC["hand"], "fingers": [finger]}
    with pytest.raises(RobotError, match=r"hand.fingers\[0\].links: 'panda_link3' is not a hand link"):
        load_robot(write_spec(tmp_path, {**GRIPPER_SPEC, "hand": hand}))


def test_mount_with_a_hand_urdf_missing_a_mesh(tmp_path):
    urdf = (ROBOTS_DIR / "barrett_hand.urdf").read_text().replace(
        '<geometry><cylinder radius="0.0425" length="0.07"/></geometry>',
        '<geometry><mesh filename="palm.stl"/></geometry>', 1)
    (tmp_path / "hand.urdf").write_text(urdf)
    mount = {**BARRETT_SPEC["mount"], "hand_urdf": {"file": "hand.urdf"}}
    with pytest.raises(RobotError, match=r"hand.urdf: mesh.filename: mesh file not found: palm.stl"):
        load_robot(write_spec(tmp_path, {**BARRETT_SPEC, "mount": mount}))


def test_urdf_errors_name_the_element(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text('<robot name="r"><link name="a"/><link name="b"/>'
                    '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                    '<axis xyz="0 0 1"/><limit lower="1" upper="0"/></joint></robot>')
    with pytest.raises(RobotError, match=r"bad.urdf: joint\[j\].limit: lower 1.0 > upper 0.0"):
        parse_urdf(path)
    path.write_text('<robot name="r"><link name="a"/><joint name="j" type="ball"/></robot>')
    with pytest.raises(RobotError, match=r"bad.urdf: joint\[j\].type: joint type 'ball' not supported"):
        parse_urdf(path)
    path.write_text("<robot><link")
    with pytest.raises(RobotError, match=r"bad.urdf: invalid XML"):
        parse_urdf(path)


def test_tcp_must_be_rigid_with_the_palm(tmp_path):
    frames = {**GRIPPER_SPEC["tool_frames"], "tcp": {"link": "panda_leftfinger"}}
    with pytest.raises(RobotError, match=r"tool_frames.tcp.link: the tcp frame must be rigidly attached to the palm"):
        load_robot(write_spec(tmp_path, {**GRIPPER_SPEC, "tool_frames": frames}))


def test_urdf_source_from_a_missing_package_or_distribution(tmp_path):
    spec = {**GRIPPER_SPEC, "urdf": {"package": "no_such_package_xyz", "path": "robot.urdf"}}
    with pytest.raises(RobotError, match=r"robot.yaml: urdf.package: Python package 'no_such_package_xyz' is not"):
        load_robot(write_spec(tmp_path, spec))
    spec = {**GRIPPER_SPEC, "urdf": {"distribution": "no-such-dist-xyz", "path": "robot.urdf"}}
    with pytest.raises(RobotError, match=r"urdf.distribution: distribution 'no-such-dist-xyz' is not installed "
                                         r"\(pip install no-such-dist-xyz\)"):
        load_robot(write_spec(tmp_path, spec))
    spec = {**GRIPPER_SPEC, "urdf": {"file": "a.urdf", "package": "pybullet_data", "path": "a.urdf"}}
    with pytest.raises(RobotError, match=r"urdf: give exactly one of"):
        load_robot(write_spec(tmp_path, spec))


SALISBURY_SPEC = yaml.safe_load((ROBOTS_DIR / "panda_salisbury.yaml").read_text())


def bad_salisbury(tmp_path: Path, case: str) -> tuple[Path, str]:
    """A copy of the Salisbury spec (and its URDF) broken in one way, and the field at fault."""
    import copy

    spec = copy.deepcopy(SALISBURY_SPEC)
    urdf = (ROBOTS_DIR / "salisbury_hand.urdf").read_text()
    hand = spec["hand"]
    if case == "unknown finger link":
        hand["fingers"][0]["links"] = ["sal_f1_prox", "sal_f1_nail"]
        field = "hand.fingers[0].links: 'sal_f1_nail' is not a hand link"
    elif case == "coupling to an unknown joint":
        hand["actuators"][1]["joints"] = {"sal_f1_knee_joint": 1.0}
        field = "hand.actuators[1].joints: 'sal_f1_knee_joint' is not a hand joint"
    elif case == "pre-shape of the wrong length":
        hand["preshapes"]["pinch"] = [0.0, 0.3, 0.4]
        field = "hand.preshapes.pinch: expected 9 values"
    elif case == "pre-shape outside the limits":
        hand["preshapes"]["wide"] = [0.0, -1.0, 0.0] * 3
        field = "hand.preshapes.wide: expected 9 values"
    elif case == "finger without collision geometry":
        for link in hand["fingers"][1]["links"]:
            start = urdf.index(f'<link name="{link}">')
            block = urdf[start:urdf.index("</link>", start)]
            urdf = urdf.replace(block, re.sub(r"<collision>.*?</collision>", "", block, flags=re.S))
        field = "hand.fingers[1].links: none of the links sal_f2_prox, sal_f2_dist, sal_f2_tip has <collision>"
    else:
        raise ValueError(case)
    (tmp_path / "salisbury_hand.urdf").write_text(urdf)
    return write_spec(tmp_path, spec, "my_hand.yaml"), field


BAD_HAND_SPECS = ["unknown finger link", "coupling to an unknown joint", "pre-shape of the wrong length",
                  "pre-shape outside the limits", "finger without collision geometry"]


@pytest.mark.parametrize("case", BAD_HAND_SPECS)
def test_bad_hand_specs_name_the_file_and_the_field(tmp_path, case):
    path, field = bad_salisbury(tmp_path, case)
    with pytest.raises(RobotError) as error:
        load_robot(path)
    assert str(error.value).startswith(f"{path.resolve()}: {field}")


@pytest.mark.parametrize("case", BAD_HAND_SPECS)
def test_a_bad_hand_spec_exits_2_with_one_line_naming_the_file_and_the_field(tmp_path, capsys, case):
    from graspplan.cli import main

    path, field = bad_salisbury(tmp_path, case)
    box = Path(__file__).resolve().parents[1] / "experiment" / "box_barrett.yaml"
    config = tmp_path / "exp.yaml"
    config.write_text(f"extends: {box}\nrobot: {path}\nplanner: {{preshape: wide}}\n")
    out = tmp_path / "out"
    assert main(["run", str(config), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and str(path.resolve()) in lines[0] and field in lines[0], lines
    assert not (out.exists() and any(out.iterdir()))
