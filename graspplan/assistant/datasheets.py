"""Joint acceleration limits of common arms, which URDFs do not carry, with where each comes from.

Arm makers publish velocity limits (the URDFs have them) but few publish acceleration limits; where
the maker does not, the value is the one the maker's own motion-planning configuration uses. An arm
not in the table gets :data:`DEFAULT_ACCELERATION` (revolute joints) or
:data:`DEFAULT_LINEAR_ACCELERATION` (prismatic joints), conservative on purpose.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

DEFAULT_ACCELERATION = 5.0
"""rad/s^2 for a revolute joint without a datasheet value: the lowest arm value of the table
(Universal Robots' conservative MoveIt choice); slow for a small arm, safe for a large one."""
DEFAULT_LINEAR_ACCELERATION = 1.0
"""m/s^2 for a prismatic joint without a datasheet value (a gripper jaw, a linear axis)."""


@dataclass(frozen=True)
class ArmDatasheet:
    """Acceleration limits of one arm model.

    Attributes:
        model: the name ``--arm-model`` takes, e.g. "ur5e".
        pattern: regular expression searched in the URDF's robot name and file name (lower case,
            letters and digits only) to recognise the arm.
        accelerations: rad/s^2, one per arm joint from the base to the flange.
        source: where the values come from.
    """

    model: str
    pattern: str
    accelerations: tuple[float, ...]
    source: str


_FRANKA = "Franka Control Interface documentation, Panda joint limits (frankaemika.github.io/docs/control_parameters.html)"
_UR = ("Universal Robots' ur_moveit_config joint_limits.yaml (Universal_Robots_ROS2_Driver), the same for every "
       "UR model: chosen conservatively there, the arm itself limits torques, not accelerations")
_GEN3 = ("Kinova Gen3 user guide (EN-UG-014), actuator limits: 297.94 deg/s^2 for the large actuators (joints 1-4), "
         "572.95 deg/s^2 for the small ones (joints 5-7)")
_IIWA = ("KUKA publishes no joint acceleration limits; 10 rad/s^2 per joint is the value of the LBR MoveIt "
         "configurations of lbr_fri_ros2_stack (lbr_moveit_config)")

ARM_DATASHEETS: tuple[ArmDatasheet, ...] = (
    ArmDatasheet("panda", r"panda", (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0), _FRANKA),
    ArmDatasheet("ur3e", r"ur3e", (5.0,) * 6, _UR),
    ArmDatasheet("ur5e", r"ur5e", (5.0,) * 6, _UR),
    ArmDatasheet("ur10e", r"ur10e", (5.0,) * 6, _UR),
    ArmDatasheet("ur3", r"ur3(?![e0-9])", (5.0,) * 6, _UR),
    ArmDatasheet("ur5", r"ur5(?![e0-9])", (5.0,) * 6, _UR),
    ArmDatasheet("ur10", r"ur10(?![e0-9])", (5.0,) * 6, _UR),
    ArmDatasheet("gen3", r"gen3", (5.2, 5.2, 5.2, 5.2, 10.0, 10.0, 10.0), _GEN3),
    ArmDatasheet("iiwa7", r"iiwa\D*7", (10.0,) * 7, _IIWA),
    ArmDatasheet("iiwa14", r"iiwa\D*14", (10.0,) * 7, _IIWA),
)


def _normalised(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def datasheet_named(model: str) -> ArmDatasheet | None:
    """The table entry of ``model`` (e.g. "ur5"), None if there is none."""
    return next((d for d in ARM_DATASHEETS if d.model == model), None)


def find_datasheet(names: tuple[str, ...], n_joints: int) -> ArmDatasheet | None:
    """The first entry whose pattern occurs in one of ``names`` (a URDF's robot name, its file name)
    and which has ``n_joints`` values; None when no entry fits."""
    for datasheet in ARM_DATASHEETS:
        if len(datasheet.accelerations) == n_joints and any(
                re.search(datasheet.pattern, _normalised(name)) for name in names):
            return datasheet
    return None
