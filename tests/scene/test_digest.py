"""graspplan.scene.digest: a robot's hash follows the content of its files, not where they are installed."""

import re
import shutil
from pathlib import Path
from types import SimpleNamespace

from graspplan.robot import load_robot
from graspplan.scene.digest import robot_digest


def installed_elsewhere(robot, root: Path) -> SimpleNamespace:
    """The robot's spec and assembled URDF with every mesh it names copied under ``root`` and named
    relative to the URDF there (as another installation would have them)."""
    text = Path(robot.urdf_path).read_text()
    copies: dict[str, str] = {}

    def relocate(match: re.Match) -> str:
        source = match.group(1)
        if source not in copies:
            copies[source] = f"meshes/{len(copies)}{Path(source).suffix}"
            (root / "meshes").mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, root / copies[source])
        return f'filename="{copies[source]}"'

    (root / "robot.urdf").write_text(re.sub(r'filename="([^"]*)"', relocate, text))
    shutil.copyfile(robot.spec_path, root / "spec.yaml")
    assert copies, "the robot names no mesh file"
    return SimpleNamespace(spec_path=root / "spec.yaml", urdf_path=root / "robot.urdf", meshes=copies)


def test_the_same_robot_installed_elsewhere_has_the_same_hash_and_a_changed_mesh_does_not(tmp_path):
    robot = load_robot("panda_barrett")
    elsewhere = installed_elsewhere(robot, tmp_path / "b")
    assert robot_digest(elsewhere) == robot_digest(robot)

    mesh = tmp_path / "b" / next(iter(elsewhere.meshes.values()))
    mesh.write_bytes(mesh.read_bytes() + b"\n# one more line\n")
    assert robot_digest(elsewhere) != robot_digest(robot)


def test_a_changed_urdf_or_spec_changes_the_hash(tmp_path):
    robot = load_robot("panda_barrett")
    elsewhere = installed_elsewhere(robot, tmp_path / "b")
    urdf = elsewhere.urdf_path.read_text()
    elsewhere.urdf_path.write_text(urdf.replace('effort="', 'effort="1', 1))
    assert robot_digest(elsewhere) != robot_digest(robot)
    elsewhere.urdf_path.write_text(urdf)
    elsewhere.spec_path.write_text(elsewhere.spec_path.read_text() + "\n# a comment\n")
    assert robot_digest(elsewhere) != robot_digest(robot)
