"""The robot spec file (envs/robots/<name>.yaml): where the URDF comes from, which joints form the
arm and the hand, tool frames, limits URDFs lack (acceleration), hand actuators, couplings, fingers
and pre-shapes.

Every number is finite and within a range: offsets within +-MAX_COORDINATE_M [m], angles within
one turn either way [rad], joint values (actuator limits, home and pre-shapes) within +-MAX_JOINT
[rad or m], coupling ratios and closing directions within +-MAX_RATIO, acceleration limits in
[1e-3, 1e4] rad/s^2 (slower ones stretch a motion of a second into hours of trajectory samples).
The model (:class:`graspplan.robot.RobotModel`) checks what needs the URDF (joint names, limits).
"""

from __future__ import annotations

import importlib
import importlib.metadata
from pathlib import Path

from typing import Annotated

from pydantic import Field

from graspplan.errors import RobotError
from graspplan.ranges import MAX_ANGLE_RAD, MAX_COORDINATE_M
from graspplan.schema import StrictModel

# Joint values [rad or m]: a revolute joint turns a few times at most (continuous ones are given one
# turn either way by the model), a prismatic one moves metres.
MAX_JOINT = 4 * 3.141592653589793
# A coupling ratio (distal joint per actuated coordinate) or a closing direction component.
MAX_RATIO = 100.0
Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)]
Angle = Annotated[float, Field(ge=-MAX_ANGLE_RAD, le=MAX_ANGLE_RAD)]
Offset = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
Angles = Annotated[list[Angle], Field(min_length=3, max_length=3)]
JointValue = Annotated[float, Field(ge=-MAX_JOINT, le=MAX_JOINT)]
Ratio = Annotated[float, Field(ge=-MAX_RATIO, le=MAX_RATIO)]
AccelerationLimit = Annotated[float, Field(ge=1e-3, le=1e4)]


class UrdfSource(StrictModel):
    """A URDF file: ``file`` relative to the spec's folder, or ``path`` inside an installed Python
    package (``package``: its import name, e.g. pybullet_data) or inside an installed distribution's
    files (``distribution``: its PyPI name, e.g. example-robot-data, whose data is not a module)."""

    file: str | None = None
    package: str | None = None
    distribution: str | None = None
    path: str | None = None

    def resolve(self, spec_path: Path, field: str) -> Path:
        given = [k for k in ("file", "package", "distribution") if getattr(self, k) is not None]
        if len(given) != 1:
            raise RobotError("give exactly one of 'file', 'package' + 'path', 'distribution' + 'path'",
                             source=spec_path, field=field)
        if self.file is not None:
            out = (spec_path.parent / self.file).resolve()
        else:
            if self.path is None:
                raise RobotError(f"'{given[0]}' needs 'path'", source=spec_path, field=f"{field}.path")
            if self.package is not None:
                try:
                    out = Path(importlib.import_module(self.package).__file__).parent / self.path
                except ImportError:
                    raise RobotError(f"Python package {self.package!r} is not installed",
                                     source=spec_path, field=f"{field}.package") from None
            else:
                try:
                    out = Path(importlib.metadata.distribution(self.distribution).locate_file(self.path))
                except importlib.metadata.PackageNotFoundError:
                    raise RobotError(f"distribution {self.distribution!r} is not installed (pip install "
                                     f"{self.distribution})", source=spec_path, field=f"{field}.distribution") from None
        if not out.is_file():
            raise RobotError(f"URDF file not found: {out}", source=spec_path, field=field)
        return out


class Frame(StrictModel):
    """A frame rigidly attached to ``link``, offset by ``xyz`` (m) and URDF-style ``rpy`` (rad)."""

    link: str
    xyz: Offset = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Angles = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class Mount(StrictModel):
    """Mount a hand URDF on a link of the arm URDF with a fixed joint, after removing links."""

    hand_urdf: UrdfSource
    parent_link: str
    xyz: Offset = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Angles = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    remove_links: list[str] = Field(default_factory=list)
    hand_joint_damping: float | None = Field(default=None, ge=0)
    """Viscous damping [N m s/rad or N s/m] written into every hand joint's ``<dynamics>`` in the
    assembled URDF, replacing the hand URDF's (None keeps it). Physics engines read it; a damping
    far above what a link's inertia can bear at the simulation step makes them unstable."""


class Actuator(StrictModel):
    """One hand coordinate u_i: each listed joint moves by ratio * u_i (coupling).

    ``effort`` [N m, or N for a prismatic coordinate]: the largest generalised force of the
    actuator's motor; when given it replaces the URDF effort limits of the joints it drives
    (joint effort = |ratio| * effort), for hand URDFs whose limits are not the hardware's."""

    name: str
    lower: JointValue
    upper: JointValue
    joints: dict[str, Ratio] = Field(min_length=1)
    effort: float | None = Field(default=None, gt=0)


class FingerSpec(StrictModel):
    """A finger: its links and the direction in actuator space (by actuator name) that closes it."""

    name: str
    links: list[str] = Field(min_length=1)
    closing: dict[str, Ratio] = Field(min_length=1)


class HandSpec(StrictModel):
    name: str
    palm_link: str
    actuators: list[Actuator] = Field(min_length=1)
    fingers: list[FingerSpec] = Field(min_length=1)
    preshapes: dict[str, list[JointValue]]
    synergies: dict[str, dict[str, Ratio]] = Field(default_factory=dict)
    """Closing synergies (GraspIt!'s eigengrasps): name -> a direction in actuator space, by
    actuator name; each finger closes along the synergy's components on its own closing actuators
    (a finger the synergy leaves out stays where it is)."""
    preshape_synergies: dict[str, str] = Field(default_factory=dict)
    """Pre-shape name -> the synergy a hand in that pre-shape closes along (others: each finger's
    own closing direction)."""


class RobotSpec(StrictModel):
    name: str
    urdf: UrdfSource
    mount: Mount | None = None
    arm_joints: list[str] = Field(min_length=1)
    acceleration_limits: dict[str, AccelerationLimit]
    arm_home: list[JointValue]
    home_preshape: str = "open"
    tool_frames: dict[str, Frame]
    hand: HandSpec
