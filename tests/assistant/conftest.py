from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ROBOTS = REPO / "envs" / "robots"
UR5 = "example-robot-data:cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_joint_limited_robot.urdf"
PANDA = "pybullet_data:franka_panda/panda.urdf"
BARRETT = str(ROBOTS / "barrett_hand.urdf")


@pytest.fixture(scope="session")
def ur5_spec(tmp_path_factory):
    """The UR5 with the three-finger hand on tool0, set up into a fresh folder."""
    from graspplan.assistant import propose_spec, write_spec

    out = tmp_path_factory.mktemp("ur5") / "ur5_setup.yaml"
    proposal = propose_spec(UR5, "tool0", out, hand=BARRETT)
    return proposal, write_spec(proposal)


@pytest.fixture(scope="session")
def panda_spec(tmp_path_factory):
    """The Panda with its own gripper (no hand URDF), set up by the command line over an older file."""
    from graspplan.cli import main

    out = tmp_path_factory.mktemp("panda") / "panda_setup.yaml"
    out.write_text("# an older spec\n")
    code = main(["robot", "setup", PANDA, "--tip", "panda_link8", "--out", str(out), "--force"])
    return code, out
