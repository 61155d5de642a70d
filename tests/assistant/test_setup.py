"""graspplan robot setup: specs proposed from URDFs load, agree with pybullet and with the facts the
shipped specs were written from by hand; bad input is one line naming the file and the option."""

import numpy as np
import pytest
import yaml

from graspplan.assistant.datasheets import find_datasheet
from graspplan.assistant.self_collision import SelfCollision
from graspplan.cli import main
from graspplan.robot import load_robot
from graspplan.scene.acm import random_configurations

from .conftest import BARRETT, PANDA, ROBOTS, UR5


def fk_error(robot, n=20, seed=0):
    Q = random_configurations(robot, np.random.default_rng(seed), n)
    return max(float(np.max(np.abs(robot.link_transforms(q) - robot.pybullet_link_transforms(q)))) for q in Q)


def test_ur5_spec_loads_and_its_kinematics_match_pybullet(ur5_spec):
    proposal, path = ur5_spec
    robot = load_robot(path)
    assert fk_error(robot) <= 1e-6
    assert robot.joint_names[:6] == ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                                     "wrist_2_joint", "wrist_3_joint")
    assert robot.tool_frame_link("flange") == "tool0" and robot.hand.palm_link == "bh_palm"
    # Universal Robots' MoveIt limits, and the URDF's velocity limits
    np.testing.assert_array_equal(robot.acceleration_limits[:6], 5.0)
    assert robot.velocity_limits[0] == pytest.approx(3.15) and robot.velocity_limits[5] == pytest.approx(3.2)


def test_ur5_hand_matches_the_hand_written_barrett_spec(ur5_spec):
    """The couplings come from the URDF's mimic tags, the closing senses and the spherical spread
    from the geometry: they agree with panda_barrett.yaml, written by hand from the BH8's data."""
    robot = load_robot(ur5_spec[1])
    reference = load_robot("panda_barrett").hand
    hand = robot.hand
    assert hand.n_actuated == reference.n_actuated == 4
    np.testing.assert_allclose(hand.coupling, reference.coupling, atol=1e-6)
    np.testing.assert_allclose(np.array([f.closing_direction for f in hand.fingers]),
                               np.array([f.closing_direction for f in reference.fingers]))
    assert [f.link_names for f in hand.fingers] == [f.link_names for f in reference.fingers]
    # the three fingers 120 degrees apart (the BH8's spherical grasp): spread pi/3
    np.testing.assert_allclose(hand.preshapes["spherical"], reference.preshapes["spherical"], atol=1e-6)
    np.testing.assert_array_equal(hand.preshapes["open"], 0.0)


def test_ur5_tcp_lies_between_the_fingertips_on_the_palm_axis(ur5_spec):
    hand = load_robot(ur5_spec[1]).hand
    T = hand.T_palm_tcp
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-12)   # the approach is the palm normal
    assert np.linalg.norm(T[:2, 3]) < 0.005                        # on the palm's axis
    # above the palm surface (z = 0.07) and below the straight fingertips (about 0.22)
    assert 0.07 < T[2, 3] < 0.22


def test_ur5_home_is_free_and_the_collision_matrix_is_cached(ur5_spec):
    proposal, path = ur5_spec
    robot = load_robot(path)
    checker = SelfCollision.of(robot)
    assert not checker.in_collision(robot.q_home)
    assert np.all(robot.link_transforms(robot.q_home)[:, 2, 3] >= -1e-9)  # above the base plane
    tcp = robot.tool_pose(robot.q_home)
    assert tcp[0, 3] > 0.2 and tcp[2, 2] == pytest.approx(-1.0, abs=1e-3)  # in front, pointing down
    acm_files = list((robot.urdf_path.parent.parent / "acm").glob(f"{robot.name}-*.json"))
    assert acm_files, "the allowed-collision matrix was not cached"


def test_the_written_file_reads_back_to_the_proposal_and_comments_every_section(ur5_spec):
    proposal, path = ur5_spec
    text = path.read_text()
    data = yaml.safe_load(text)
    assert data["urdf"] == {"distribution": "example-robot-data", "path": UR5.split(":", 1)[1]}
    assert data["mount"]["hand_urdf"]["file"].endswith("barrett_hand.urdf")
    for phrase in ("ur_moveit_config", "URDF limits", "home:", "tcp (grasp centre", "mimic", "allowed-collision"):
        assert phrase in text
    assert load_robot(path).spec_path == path.resolve()


def test_panda_with_its_own_gripper(panda_spec):
    """No hand URDF: the hand is the arm URDF's gripper below the tip; the Franka datasheet values."""
    code, path = panda_spec
    assert code == 0
    robot = load_robot(path)
    shipped = load_robot("panda_gripper")
    assert fk_error(robot) <= 1e-6
    assert robot.joint_names == shipped.joint_names
    np.testing.assert_array_equal(robot.acceleration_limits[:7], shipped.acceleration_limits[:7])
    hand = robot.hand
    assert hand.palm_link == "panda_hand"
    np.testing.assert_array_equal(hand.coupling, shipped.hand.coupling)  # finger 2 mimics finger 1
    assert [f.closing_direction.tolist() for f in hand.fingers] == [[-1.0], [-1.0]]  # closing: opening shrinks
    np.testing.assert_array_equal(hand.preshapes["open"], [0.04])
    assert "spherical" not in hand.preshapes
    np.testing.assert_allclose(hand.T_palm_tcp[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(hand.T_palm_tcp[:2, 3], 0.0, atol=1e-6)
    # between the jaws: below their tips (0.0584 + 0.054 m) and beyond the palm (0.066 m)
    assert 0.066 < hand.T_palm_tcp[2, 3] < 0.112


def test_panda_mount_replaces_the_gripper_as_the_hand_written_spec_does(tmp_path):
    from graspplan.assistant import propose_spec

    proposal = propose_spec(PANDA, "panda_link8", tmp_path / "pb.yaml", hand=BARRETT, mount_rpy=(0, 0, -0.785398))
    shipped = yaml.safe_load((ROBOTS / "panda_barrett.yaml").read_text())
    assert sorted(proposal.spec.mount.remove_links) == sorted(shipped["mount"]["remove_links"])
    assert proposal.datasheet.model == "panda"


@pytest.mark.parametrize("names, n, model", [
    (("ur5", "ur5_joint_limited_robot"), 6, "ur5"), (("ur5e",), 6, "ur5e"), (("ur10_robot",), 6, "ur10"),
    (("panda",), 7, "panda"), (("GEN3_URDF_V12",), 7, "gen3"), (("lbr_iiwa_14_r820",), 7, "iiwa14"),
    (("iiwa7",), 7, "iiwa7"), (("ur5",), 7, None), (("my_arm",), 6, None), (("ur30",), 6, None),
])
def test_datasheet_recognised_by_name_and_joint_count(names, n, model):
    found = find_datasheet(names, n)
    assert (found.model if found else None) == model


def run(capsys, *args):
    code = main(["robot", "setup", *args])
    captured = capsys.readouterr()
    return code, captured.err.strip().splitlines()


def test_bad_input_is_one_line_naming_the_file_and_the_option(tmp_path, capsys):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot>")
    out = str(tmp_path / "x.yaml")
    cases = [
        ((str(broken), "--tip", "a", "--out", out), [str(broken), "invalid XML"]),
        ((UR5, "--tip", "no_such_link", "--out", out), ["ur5_joint_limited_robot.urdf", "--tip", "no_such_link"]),
        ((UR5, "--tip", "base_link", "--out", out), ["--tip", "no movable joint"]),
        ((UR5, "--tip", "tool0", "--hand", BARRETT, "--mount-link", "flange_x", "--out", out),
         ["--mount-link", "flange_x"]),
        ((UR5, "--tip", "tool0", "--out", out), ["--hand", "no movable joint below the tip"]),
        ((str(tmp_path / "missing.urdf"), "--tip", "a", "--out", out), ["missing.urdf", "ARM_URDF"]),
        (("no-such-distribution:robot.urdf", "--tip", "a", "--out", out), ["ARM_URDF", "not installed"]),
    ]
    for args, expected in cases:
        code, err = run(capsys, *args)
        assert code == 2 and len(err) == 1, (args, err)
        assert all(e in err[0] for e in expected), (args, err)
    assert not (tmp_path / "x.yaml").exists()


def test_an_existing_spec_is_kept_without_force(tmp_path, capsys):
    """(--force overwrites: the panda_spec fixture writes over an older file.)"""
    out = tmp_path / "mine.yaml"
    out.write_text("# my edits\n")
    code, err = run(capsys, PANDA, "--tip", "panda_link8", "--out", str(out))
    assert code == 2 and len(err) == 1 and "--out" in err[0] and "--force" in err[0]
    assert out.read_text() == "# my edits\n"
