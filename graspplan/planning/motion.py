"""Collision-free motion between configurations with OMPL's RRTConnect.

:func:`plan_motion` plans from a start configuration to a goal configuration or to a goal region of
configurations produced lazily (:class:`GoalConfigurations`, e.g. IK solutions of ranked grasps),
simplifies the path with OMPL's ``PathSimplifier`` and re-checks it densely before returning it.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from graspplan import signals
from graspplan.planning.ompl_setup import seed_ompl
from graspplan.planning.result import PlanStats, PlanStatus
from graspplan.planning.space import ConfigSpace, check_configuration

log = logging.getLogger(__name__)

DENSE_FACTOR = 4
"""The dense re-check uses the space's resolution divided by this."""


class GoalConfigurations(ob.GoalSampleableRegion):
    """An OMPL goal region made of configurations taken one at a time from an iterable.

    OMPL asks for a new goal sample only when it wants one (RRTConnect: when its goal tree is small
    compared to the goals seen), so an expensive producer (IK of the next-best grasp) runs lazily, in
    the planner's thread, deterministically.

    Args:
        cspace: the configuration space.
        configs: iterable of configurations, each shape (n,).
        threshold: joint-space distance (rad) within which a state satisfies the goal.
    """

    def __init__(self, cspace: ConfigSpace, configs: Iterable[np.ndarray], threshold: float = 1e-6):
        super().__init__(cspace.si)
        self.setThreshold(threshold)
        self._cspace = cspace
        self._source: Iterator[np.ndarray] | None = iter(configs)
        self._goals: list[np.ndarray] = []
        self._sampled = 0
        self._pull()

    def _pull(self) -> bool:
        """Take the next configuration from the source; False once it is exhausted."""
        if self._source is None:
            return False
        try:
            x = next(self._source)
        except StopIteration:
            self._source = None
            return False
        self._goals.append(check_configuration(x, self._cspace.dim, f"goal configuration {len(self._goals)}"))
        return True

    @property
    def goals(self) -> np.ndarray:
        """The configurations produced so far, shape (k, n)."""
        return np.array(self._goals).reshape(-1, self._cspace.dim)

    def sampleGoal(self, state: ob.State) -> None:  # noqa: N802 (OMPL's name)
        if self._sampled >= len(self._goals):
            self._pull()
        # Cycle through the known goals once the source is exhausted.
        self._cspace.to_state(self._goals[self._sampled % len(self._goals)], state)
        self._sampled += 1

    def maxSampleCount(self) -> int:  # noqa: N802
        return len(self._goals) + (0 if self._source is None else 1)

    def couldSample(self) -> bool:  # noqa: N802
        return self._source is not None

    def distanceGoal(self, state: ob.State) -> float:  # noqa: N802
        if not self._goals:
            return math.inf
        x = self._cspace.to_array(state)
        return float(np.min(np.linalg.norm(self.goals - x, axis=1)))


@dataclass(frozen=True)
class MotionPlan:
    """Result of :func:`plan_motion`.

    Attributes:
        status: SOLVED, TIMEOUT, START_INVALID, GOAL_INVALID, INVALID_INPUT or PATH_INVALID.
        waypoints: the simplified, densely re-checked path, shape (m, n); (0, n) unless solved.
        goal_index: for a goal region, the index of the goal configuration reached; else 0.
        stats: time, tree size and validity checks of this query.
        message: why it is not solved ('' when solved).
    """

    status: PlanStatus
    waypoints: np.ndarray
    goal_index: int = 0
    stats: PlanStats = field(default_factory=PlanStats)
    message: str = ""

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED


def simplify_path(cspace: ConfigSpace, waypoints: np.ndarray) -> np.ndarray:
    """Shorten a valid path (m, n) with OMPL's PathSimplifier; returns it unchanged if the
    simplified one fails the dense re-check.

    ``simplifyMax`` runs OMPL's bounded sequence (vertex reduction, shortcuts, B-spline smoothing)
    without a time limit, so the result depends on the seed only (call :func:`seed_ompl` first),
    never on how fast the machine is.
    """
    if len(waypoints) <= 2:
        return waypoints
    path = og.PathGeometric(cspace.si, [cspace.to_state(x) for x in waypoints])
    og.PathSimplifier(cspace.si).simplifyMax(path)
    simplified = cspace.path_array(path)
    if cspace.path_valid(simplified, cspace.resolution / DENSE_FACTOR):
        return simplified
    log.debug("simplified path failed the dense re-check; keeping the unsimplified one")
    return waypoints


def _termination(time_limit: float, max_iterations: int | None) -> ob.PlannerTerminationCondition:
    """OMPL's termination condition: the time limit [s], that many evaluations, or a signal recorded
    by :mod:`graspplan.signals` (one a library swallowed), whichever comes first."""
    timed = ob.timedPlannerTerminationCondition(float(time_limit))
    evaluations = [0]

    def stop() -> bool:  # refers to no OMPL object: no cycle through C++ (see ompl_setup)
        evaluations[0] += 1
        return signals.received() is not None or (max_iterations is not None and evaluations[0] > max_iterations)

    return ob.plannerOrTerminationCondition(timed, ob.PlannerTerminationCondition(stop))


def _fail(status: PlanStatus, n: int, message: str, stats: PlanStats | None = None) -> MotionPlan:
    log.info("motion planning: %s: %s", status.value, message)
    return MotionPlan(status=status, waypoints=np.zeros((0, n)), stats=stats or PlanStats(), message=message)


def plan_motion(
    cspace: ConfigSpace,
    x_start,
    goal,
    *,
    time_limit: float,
    seed: int,
    step_size: float = 0.0,
    simplify: bool = True,
    max_iterations: int | None = None,
) -> MotionPlan:
    """Plan a collision-free path with RRTConnect.

    Args:
        cspace: the configuration space (its validity checker and resolution are used).
        x_start: start configuration, shape (n,).
        goal: a goal configuration of shape (n,), or a :class:`GoalConfigurations` region.
        time_limit: planning budget, s, > 0 (path simplification comes on top).
        seed: seeds OMPL (see :mod:`graspplan.planning.ompl_setup`).
        step_size: RRTConnect range (rad); 0 lets OMPL choose (20% of the space's extent).
        simplify: shorten the path with OMPL's PathSimplifier.
        max_iterations: stop RRTConnect after this many iterations (evaluations of its termination
            condition, one per tree extension plus those while it waits for a first goal), >= 1;
            None: the time limit alone. A search that ends here, not at the time limit, depends on
            the seed only.

    Returns:
        A :class:`MotionPlan`; its path starts at ``x_start``, ends at a goal and is collision-free
        when re-checked at a quarter of the space's resolution.
    """
    n = cspace.dim
    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        return _fail(PlanStatus.INVALID_INPUT, n, f"time_limit: expected a finite number > 0 s, got {time_limit!r}")
    try:
        x_start = check_configuration(x_start, n, "start")
        x_goal = None if isinstance(goal, GoalConfigurations) else check_configuration(goal, n, "goal")
    except ValueError as exc:
        return _fail(PlanStatus.INVALID_INPUT, n, str(exc))
    if max_iterations is not None and not (isinstance(max_iterations, (int, np.integer)) and max_iterations >= 1):
        return _fail(PlanStatus.INVALID_INPUT, n, f"max_iterations: expected an integer >= 1 or None, "
                     f"got {max_iterations!r}")
    checks_before = cspace.checks
    if not cspace.is_valid(x_start):
        where = "outside the joint limits" if not cspace.within_bounds(x_start) else "in collision"
        return _fail(PlanStatus.START_INVALID, n, f"start configuration is {where}")
    if x_goal is not None and not cspace.is_valid(x_goal):
        where = "outside the joint limits" if not cspace.within_bounds(x_goal) else "in collision"
        return _fail(PlanStatus.GOAL_INVALID, n, f"goal configuration is {where}")

    seed_ompl(seed)
    t0 = time.perf_counter()
    pdef = ob.ProblemDefinition(cspace.si)
    pdef.addStartState(cspace.to_state(x_start))
    if x_goal is None:
        pdef.setGoal(goal)
    else:
        pdef.setGoalState(cspace.to_state(x_goal), 1e-9)
    planner = og.RRTConnect(cspace.si)
    if step_size > 0:
        planner.setRange(step_size)
    planner.setProblemDefinition(pdef)
    planner.setup()
    status = planner.solve(_termination(time_limit, max_iterations))
    signals.check()
    data = ob.PlannerData(cspace.si)
    planner.getPlannerData(data)
    tree_size = data.numVertices()
    del data
    exact = status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION

    def stats() -> PlanStats:
        return PlanStats(planning_time_s=time.perf_counter() - t0, tree_size=tree_size,
                         collision_checks=cspace.checks - checks_before, iterations=tree_size)

    if not exact:
        budget = "" if max_iterations is None else f" and {max_iterations} iterations"
        return _fail(PlanStatus.TIMEOUT, n, f"no path within {time_limit} s{budget} ({status.asString()})", stats())
    waypoints = cspace.path_array(pdef.getSolutionPath())
    if simplify:
        waypoints = simplify_path(cspace, waypoints)
    if not cspace.path_valid(waypoints, cspace.resolution / DENSE_FACTOR):
        return _fail(PlanStatus.PATH_INVALID, n, "the planned path failed the dense collision re-check", stats())
    goal_index = 0
    if x_goal is None:
        goal_index = int(np.argmin(np.linalg.norm(goal.goals - waypoints[-1], axis=1)))
    return MotionPlan(status=PlanStatus.SOLVED, waypoints=waypoints, goal_index=goal_index, stats=stats())
