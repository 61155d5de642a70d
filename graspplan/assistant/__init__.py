"""The robot setup assistant: a robot spec proposed from a user's URDFs, and checks of a spec.

:func:`propose_spec` plays the part MoveIt's Setup Assistant plays for a MoveIt configuration: from
an arm URDF, its tip link and optionally a hand URDF it proposes every field of a robot spec
(``envs/robots/*.yaml``), which :func:`write_spec` writes with a comment on each.
:func:`check_robot` reports what a user must know about a spec before planning with it, and
:func:`write_check_page` draws the robot at home with its tool frames.

This package sits above robot/, scene/ (self-collision, the allowed-collision matrix) and viz/;
nothing below imports it.
"""

from graspplan.assistant.check import RobotCheck, check_robot, write_check_page
from graspplan.assistant.setup import SpecProposal, propose_spec, write_spec

__all__ = ["RobotCheck", "SpecProposal", "check_robot", "propose_spec", "write_check_page", "write_spec"]
