"""URDF parsing details the setup assistant relies on: mimic couplings."""

import pytest

from graspplan.errors import RobotError
from graspplan.robot.registry import ROBOTS_DIR
from graspplan.robot.urdf import UrdfMimic, parse_urdf

TWO_JOINTS = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
              '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><limit lower="0" upper="1" velocity="1" effort="1"/></joint>'
              '<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><limit lower="0" upper="1" velocity="1" effort="1"/>'
              '{mimic}</joint></robot>')


def test_mimic_tags_are_read(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(TWO_JOINTS.format(mimic='<mimic joint="j1" multiplier="0.5" offset="0.1"/>'))
    joints = {j.name: j for j in parse_urdf(path).joints}
    assert joints["j1"].mimic is None and joints["j2"].mimic == UrdfMimic("j1", 0.5, 0.1)
    path.write_text(TWO_JOINTS.format(mimic='<mimic joint="j1"/>'))
    assert parse_urdf(path).joints[1].mimic == UrdfMimic("j1", 1.0, 0.0)


def test_the_barrett_hand_declares_its_couplings():
    joints = {j.name: j for j in parse_urdf(ROBOTS_DIR / "barrett_hand.urdf").joints}
    assert joints["bh_f2_spread_joint"].mimic == UrdfMimic("bh_f1_spread_joint", 1.0, 0.0)
    for f in (1, 2, 3):  # the BH8's outer link moves 48 deg while the inner one moves 140
        assert joints[f"bh_f{f}_dist_joint"].mimic == UrdfMimic(f"bh_f{f}_prox_joint", pytest.approx(48 / 140, abs=1e-6))


@pytest.mark.parametrize("mimic, field", [('<mimic joint="nope"/>', r"joint\[j2\].mimic.joint"),
                                          ('<mimic joint="j2"/>', r"joint\[j2\].mimic.joint"),
                                          ('<mimic/>', r"joint\[j2\].mimic.joint"),
                                          ('<mimic joint="j1" multiplier="x"/>', r"joint\[j2\].mimic.multiplier")])
def test_bad_mimic_tags_name_the_element(tmp_path, mimic, field):
    path = tmp_path / "r.urdf"
    path.write_text(TWO_JOINTS.format(mimic=mimic))
    with pytest.raises(RobotError, match=rf"r.urdf: {field}"):
        parse_urdf(path)


def test_a_limit_without_velocity_or_effort_is_unbounded_but_a_bad_value_is_refused(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(TWO_JOINTS.format(mimic="").replace(' velocity="1" effort="1"', "", 1))
    j1, j2 = parse_urdf(path).joints
    assert (j1.lower, j1.upper) == (0.0, 1.0) and j1.velocity == float("inf") and j1.effort == float("inf")
    assert (j2.velocity, j2.effort) == (1.0, 1.0)
    path.write_text(TWO_JOINTS.format(mimic="").replace('velocity="1"', 'velocity="fast"', 1))
    with pytest.raises(RobotError, match=r"r.urdf: joint\[j1\].limit.velocity"):
        parse_urdf(path)
