"""graspplan robot check: a sound spec passes; a tcp inside the palm, a tcp facing the palm, a link
without collision geometry and couplings against the URDF's mimic tags are found."""

import re

import pytest
import yaml

from graspplan.assistant import check_robot
from graspplan.cli import main

from .conftest import ROBOTS


def spec_copy(tmp_path, name="panda_barrett", urdf_edit=None, **changes):
    """A copy of a shipped spec in tmp_path, its hand URDF (edited by ``urdf_edit``) beside it and
    top-level or hand fields replaced."""
    data = yaml.safe_load((ROBOTS / f"{name}.yaml").read_text())
    text = (ROBOTS / "barrett_hand.urdf").read_text()
    (tmp_path / "barrett_hand.urdf").write_text(urdf_edit(text) if urdf_edit else text)
    for key, value in changes.items():
        target = data["hand"] if key in data["hand"] else data
        target[key] = value
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def gripper_check():
    return check_robot("panda_gripper")


def test_a_shipped_robot_passes(gripper_check):
    report = gripper_check
    assert report.problems == ()
    assert (report.n_dof, report.n_arm, report.n_actuated, report.n_fingers) == (9, 7, 1, 2)
    assert report.fk_max_error <= 1e-6 and report.home_free
    assert report.ik_poses == 30 and report.ik_solved >= 0.8 * report.ik_poses
    # the URDF's jaws open 0.04 m each: 0.08 m between the finger pads
    assert dict(report.apertures)["open"] == pytest.approx(0.08, abs=1e-3)
    assert dict(report.tool_frames) == {"tcp": "panda_hand", "flange": "panda_link8"}
    assert 0.0 < report.self_collision_share < 1.0 and report.dominant_pairs
    # the jaws overlap by 0.2 mm when fully closed: only the last 0.1 mm of each jaw's 40 mm collides
    assert report.hand_collision_share < 0.01


def test_a_tcp_inside_the_palm_is_found(tmp_path):
    path = spec_copy(tmp_path, tool_frames={"tcp": {"link": "bh_palm", "xyz": [0.0, 0.0, 0.03]},
                                            "flange": {"link": "panda_link8"}})
    problems = check_robot(path).problems
    assert len(problems) == 1 and "tcp is inside" in problems[0] and "'bh_palm'" in problems[0]


def test_a_tcp_facing_the_palm_is_found(tmp_path):
    path = spec_copy(tmp_path, tool_frames={"tcp": {"link": "bh_palm", "xyz": [0.0, 0.0, 0.12],
                                                    "rpy": [3.141592653589793, 0.0, 0.0]},
                                            "flange": {"link": "panda_link8"}})
    problems = check_robot(path).problems
    assert len(problems) == 1 and "z axis points towards the palm" in problems[0]


def without_collision(link):
    def edit(text):
        start = text.index(f'<link name="{link}">')
        block = text[start:text.index("</link>", start)]
        return text.replace(block, re.sub(r"<collision>.*?</collision>", "", block, flags=re.S))
    return edit


def test_a_link_without_collision_geometry_is_found(tmp_path):
    path = spec_copy(tmp_path, urdf_edit=without_collision("bh_f1_dist"))
    problems = check_robot(path).problems
    assert len(problems) == 1 and "'bh_f1_dist' has visual but no collision geometry" in problems[0]


def test_couplings_against_the_mimic_tags_are_found(tmp_path):
    data = yaml.safe_load((ROBOTS / "panda_barrett.yaml").read_text())
    actuators = data["hand"]["actuators"]
    actuators[1]["joints"]["bh_f1_dist_joint"] = 0.2  # the URDF says 0.342857
    path = spec_copy(tmp_path, actuators=actuators)
    problems = check_robot(path).problems
    assert len(problems) == 1 and "'bh_f1_dist_joint' mimics 'bh_f1_prox_joint'" in problems[0]


def test_cli_exit_status_and_page(tmp_path, capsys):
    page = tmp_path / "page.html"
    assert main(["robot", "check", "panda_gripper", "--out", str(page)]) == 0
    out = capsys.readouterr().out
    assert "home: free" in out and "PROBLEM" not in out and f"wrote {page}" in out
    assert page.read_text().lstrip().startswith("<!DOCTYPE html>")  # its content: tests/viz/test_robot_replay.py

    bad = spec_copy(tmp_path, tool_frames={"tcp": {"link": "bh_palm", "xyz": [0.0, 0.0, 0.03]},
                                           "flange": {"link": "panda_link8"}})
    assert main(["robot", "check", str(bad), "--out", str(page)]) == 1
    assert "PROBLEM: the tcp is inside" in capsys.readouterr().out

    broken = spec_copy(tmp_path, palm_link="no_such_link")
    assert main(["robot", "check", str(broken), "--out", str(page)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(broken) in err[0] and "hand.palm_link" in err[0]
