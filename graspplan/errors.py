"""The one exception hierarchy of graspplan.

Every failure the library reports on purpose is a :class:`GraspPlanError`. The CLI turns one into a
single line on stderr and exits with the class's ``exit_code``: 2 for bad input (the default), 1 when
the input was fine but no plan or grasp could be found, or the work could not be done (a solver
failed, a worker process died).
"""

from __future__ import annotations

import signal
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


class WorkerDied(GraspPlanError):
    """A worker process ended in the middle of a task: killed by a signal (the kernel's OOM killer,
    ``kill -9``) or by a crash in a C library (pybullet, fcl, OMPL, qhull). The input may be fine:
    exit status 1, as for a solver that failed.

    Args:
        pid: the worker's process id.
        exitcode: how it ended, as ``multiprocessing`` reports it (``-N``: signal N; None: unknown).
        task: what it was doing, e.g. ``"checking tabletop (development) seed 3 for panda_gripper"``.
    """

    exit_code = 1

    def __init__(self, pid: int, exitcode: int | None = None, task: str | None = None):
        self.pid, self.exitcode, self.task = pid, exitcode, task
        super().__init__(self._format())

    def _format(self) -> str:
        if self.exitcode is None:
            how = ""
        elif self.exitcode < 0:
            how = f" ({_signal_name(-self.exitcode)})"
        else:
            how = f" (exit status {self.exitcode})"
        return f"a worker process (pid {self.pid}) died{how}" + (f" while {self.task}" if self.task else "")

    def during(self, task: str) -> "WorkerDied":
        """The same death, saying what the worker was doing."""
        return WorkerDied(self.pid, self.exitcode, task)

    def __reduce__(self):
        return WorkerDied, (self.pid, self.exitcode, self.task)


def _signal_name(signum: int) -> str:
    try:
        return f"signal {signum}, {signal.Signals(signum).name}"
    except ValueError:
        return f"signal {signum}"
