"""The one exception hierarchy of graspplan.

Every failure the library reports on purpose is a :class:`GraspPlanError`. The CLI turns one into a
single line on stderr and exits with the class's ``exit_code``: 2 for bad input (the default), 1 when
the input was fine but no plan or grasp could be found.
"""

from __future__ import annotations

from os import PathLike


class GraspPlanError(Exception):
    """Root of all graspplan errors."""

    exit_code: int = 2


class InputError(GraspPlanError):
    """Bad input: a file, a field of it or an argument is wrong.

    Args:
        message: what is wrong and what was expected.
        source: the file (or other origin) the bad value came from, if any.
        field: the key path of the bad value, e.g. ``contacts[2].normal``.
    """

    def __init__(self, message: str, *, source: str | PathLike | None = None, field: str | None = None):
        self.message = message
        self.source = None if source is None else str(source)
        self.field = field
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [p for p in (self.source, self.field) if p]
        return ": ".join([*parts, self.message])


class ConfigError(InputError):
    """A YAML file (experiment config, scene, contacts file) is missing, malformed or invalid."""


class ContactError(InputError):
    """A contact is invalid (zero normal, negative friction, unknown model, ...)."""


class RobotError(InputError):
    """An unknown robot, hand, joint, link or tool frame, or a URDF that cannot be loaded."""


class SceneError(InputError):
    """A scene that cannot be built: missing mesh, object inside an obstacle, no target, ..."""


class KinematicsError(GraspPlanError):
    """A kinematic query has no answer, e.g. inverse kinematics found no solution."""

    exit_code = 1


class SolverError(GraspPlanError):
    """A numerical solver failed for a reason other than infeasibility."""

    exit_code = 1


class PlanningError(GraspPlanError):
    """No plan (or no grasp) was found for valid input."""

    exit_code = 1


class ReplayError(GraspPlanError):
    """A replay could not be written although its input was valid (the meshcat server failed)."""

    exit_code = 1
