"""One control tick of a plan's replay: the arm and hand motor commands of a schedule's step.

The physics verdict (:mod:`graspplan.sim.validate`) and the benchmarks that replay plans the way
it does (``experiments/bench_mujoco.py``) command a world through :class:`ScheduleDriver`, so that
there is one replay: the arm follows :class:`~graspplan.sim.schedule.ReplaySchedule`'s targets and
feed-forward, the hand its targets and effort bounds (:meth:`ReplaySchedule.hand_effort`) through
:class:`~graspplan.sim.schedule.SqueezeOnContact`, which is told the hand links touching the object
when "close" begins and at every step from the end of "close" on.
"""

from __future__ import annotations

import numpy as np

from graspplan.sim.schedule import ReplaySchedule, SqueezeOnContact
from graspplan.sim.world import PhysicsWorld, actuator_effort_limits


class ScheduleDriver:
    """Commands ``world`` from ``schedule`` one step at a time (stateful: the squeeze latches).

    Args:
        world: the physics world, reset to the plan's first sample.
        robot: its robot model (``hand``; the actuators' effort limits come from it).
        schedule: the run's per-step targets (:func:`~graspplan.sim.schedule.build_schedule`).
        squeeze_effort: (n_actuated,) the effort each hand actuator squeezes with [N m or N].

    Attributes:
        effort_limits: (n_actuated,) the hand actuators' effort limits [N m or N].
        squeeze: the :class:`SqueezeOnContact` of the run.
    """

    def __init__(self, world: PhysicsWorld, robot, schedule: ReplaySchedule, squeeze_effort: np.ndarray):
        self.world, self.schedule = world, schedule
        self.squeeze_effort = np.asarray(squeeze_effort, dtype=float)
        self.effort_limits = actuator_effort_limits(robot)
        self.squeeze = SqueezeOnContact(robot.hand, schedule.closes, self.effort_limits)

    def command(self, step: int) -> None:
        """Motor commands of schedule step ``step`` (0 <= step < n_steps), steps taken in order;
        the caller then steps the world."""
        schedule, world = self.schedule, self.world
        if step == schedule.close_step:
            self.squeeze.start(world.hand_object_contacts()[1])
        if step >= schedule.closed_step:
            self.squeeze.touch(world.hand_object_contacts()[1])
        world.command(schedule.q_arm[step], schedule.qd_arm[step],
                      self.squeeze.targets(schedule.u_hand[step], schedule.u_plan[step]),
                      self.squeeze.efforts(schedule.hand_effort(step, self.squeeze_effort, self.effort_limits)))

    def held_hand(self) -> tuple[np.ndarray, np.ndarray]:
        """The hand's targets [rad or m] and effort bounds [N m or N], each (n_actuated,), that hold
        the object after the schedule's last step (its last targets, the full squeeze effort)."""
        schedule = self.schedule
        return (self.squeeze.targets(schedule.u_hand[-1], schedule.u_plan[-1]),
                self.squeeze.efforts(self.squeeze_effort))
