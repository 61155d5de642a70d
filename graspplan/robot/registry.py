"""load_robot: build a RobotModel from a spec in envs/robots/<name>.yaml (or a spec file path)."""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np

from graspplan.errors import ConfigError, RobotError
from graspplan.robot.model import RobotModel, check_transform
from graspplan.robot.spec import RobotSpec
from graspplan.robot.urdf import assemble_urdf, default_cache_dir, parse_urdf
from graspplan.schema import load_yaml_model

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "envs" / "robots"


def available_robots() -> tuple[str, ...]:
    """Names of the robots with a spec in envs/robots/."""
    return tuple(sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml")))


def spec_path_of(name: str | os.PathLike) -> Path:
    """The spec file of a registered robot name, or ``name`` itself if it is a .yaml path."""
    if str(name).endswith((".yaml", ".yml")):
        return Path(name)
    path = ROBOTS_DIR / f"{name}.yaml"
    if not path.is_file():
        raise RobotError(f"unknown robot {str(name)!r}; available robots: {', '.join(available_robots())}")
    return path


def check_robot_name(name: str | None, *, source: str | os.PathLike | None, field: str) -> None:
    """RobotError naming ``source`` (the file that names the robot) and ``field`` unless ``name``
    is None, a registered robot or a readable spec file (so the error blames that file, not the
    scene the robot is put in)."""
    from graspplan.schema import check_named_file

    if name is None:
        return
    try:
        path = spec_path_of(name)
    except RobotError as exc:
        raise RobotError(exc.message, source=source, field=field) from None
    check_named_file(path, source=source, field=field, what="robot spec file", error=RobotError)


def load_robot(name: str | os.PathLike, T_world_base: np.ndarray | None = None) -> RobotModel:
    """The robot ``name`` (a registered name such as "panda_barrett", or a spec .yaml path) with its
    base at T_world_base (4, 4; identity by default). RobotError names the file and field at fault.

    Models are immutable, so repeated loads of an unchanged spec with the same base pose return the
    same instance (loading parses meshes and starts a pybullet client, about a second)."""
    path = spec_path_of(name).resolve()
    T = np.eye(4) if T_world_base is None else check_transform(T_world_base, "T_world_base")
    mtime = path.stat().st_mtime_ns if path.is_file() else 0
    return _load_robot(path, mtime, T.tobytes())


@functools.lru_cache(maxsize=32)
def _load_robot(path: Path, mtime_ns: int, T_world_base: bytes) -> RobotModel:
    try:
        spec = load_yaml_model(RobotSpec, path)
    except ConfigError as exc:  # same message, but the robot's error type
        raise RobotError(exc.message, source=exc.source, field=exc.field) from None
    return robot_from_spec(spec, path, np.frombuffer(T_world_base).reshape(4, 4).copy())


def robot_from_spec(spec: RobotSpec, spec_path: Path, T_world_base: np.ndarray | None = None) -> RobotModel:
    """The RobotModel of a validated spec, its ``file`` sources relative to ``spec_path``'s folder
    (the spec file itself need not exist: ``graspplan robot setup`` checks a spec before writing it)."""
    urdf_path = spec.urdf.resolve(spec_path, "urdf")
    if spec.mount is not None:
        mount = spec.mount
        urdf_path = assemble_urdf(urdf_path, remove_links=tuple(mount.remove_links),
                                  hand_path=mount.hand_urdf.resolve(spec_path, "mount.hand_urdf"),
                                  mount_link=mount.parent_link, mount_xyz=tuple(mount.xyz),
                                  mount_rpy=tuple(mount.rpy), name=spec.name, cache_dir=default_cache_dir(),
                                  hand_joint_damping=mount.hand_joint_damping)
    urdf = parse_urdf(urdf_path)
    return RobotModel(spec, spec_path, urdf, np.eye(4) if T_world_base is None else T_world_base)
