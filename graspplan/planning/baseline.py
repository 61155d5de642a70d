"""The classic pipeline Grasp-RRT is measured against: ranked grasps + IK + RRTConnect.

Grasps come best first (the ranked grasp set, each already solved by IK). A lazily sampled OMPL goal
region turns each, when RRTConnect asks for another goal, into a pre-grasp configuration: the tcp
backed off along its approach axis by ``approach_distance`` (Jacobian steps, collision-checked);
the hand is closed at the grasp and scored, and the lift is checked, before the pre-grasp is offered
as a goal, so any goal the planner reaches leads to a grasp that holds. The plan is transit (RRTConnect
to the pre-grasp, simplified and densely re-checked), the straight approach, closing and the lift.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from graspplan.planning.cartesian import RESOLUTION_WHY, STEPS_WHY, StepLimits, cartesian_path, check_direction
from graspplan.planning.grasp_rrt import HeldChecks, close_waypoints, lift_path
from graspplan.planning.motion import DENSE_FACTOR, GoalConfigurations, plan_motion
from graspplan.planning.problem import GraspOutcome, GraspProblem
from graspplan.planning.result import (GraspChoice, PathSegment, PlanResult, PlanStats, PlanStatus,
                                       grasp_force_fields)
from graspplan.planning.space import ConfigSpace, check_configuration
from graspplan.ranges import check_ranges, ranged

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class GraspGoal:
    """A ranked grasp solved by IK.

    Attributes:
        x_grasp: planning configuration at the grasp pose, hand in its pre-shape, shape (n,).
        score: the ranking's combined score (higher is better).
        scores: its named parts (quality, clearance, reachability).
    """

    x_grasp: np.ndarray
    score: float
    scores: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class BaselineParams:
    """Parameters of the ranked-grasp baseline.

    Attributes:
        approach_distance: pre-grasp stand-off along the approach axis, m.
        resolution: joint-space resolution of collision checking, rad.
        step_size: RRTConnect range, rad (0: OMPL's default).
        limits: per-step limits of the approach and lift motions.
        position_tolerance: Cartesian moves end within this distance, m.
        approach_steps: most Jacobian steps of one Cartesian move.
        min_epsilon: smallest epsilon a grasp may have.
        lift_height: lift after closing, m (0: none).
        lift_direction: world frame, shape (3,).
        max_iterations: RRTConnect iterations of the transit search (see
            :func:`~graspplan.planning.motion.plan_motion`), >= 1, or None for the time limit
            alone; a search that ends here depends on the seed only.

    Every number has the range its field declares (:mod:`graspplan.ranges`), which the experiment
    config's ``planner.ranked_rrtconnect`` section enforces at load.
    """

    approach_distance: float = ranged(0.08, gt=0.0, le=0.5)
    resolution: float = ranged(0.02, ge=1e-3, le=0.5, why=RESOLUTION_WHY)
    step_size: float = ranged(0.0, ge=0.0, le=10.0)
    limits: StepLimits = StepLimits()
    position_tolerance: float = ranged(1e-3, ge=1e-5, le=0.05)
    approach_steps: int = ranged(150, ge=1, le=10_000, why=STEPS_WHY)
    min_epsilon: float = ranged(0.0, ge=0.0, le=10.0)
    lift_height: float = ranged(0.1, ge=0.0, le=1.0)
    lift_direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    max_iterations: int | None = ranged(None, ge=1, le=100_000_000, integer=True,
                                        why="the time limit ends a search anyway; this bounds a typo")

    def __post_init__(self) -> None:
        check_ranges(self)
        check_direction(self.lift_direction, "lift_direction")


@dataclass(frozen=True)
class _Prepared:
    goal: GraspGoal
    approach: np.ndarray  # (k, n) pre-grasp -> grasp
    outcome: GraspOutcome
    lift: np.ndarray  # (m, n) from the closed configuration


class _GoalPreparer:
    """Turns ranked grasps into pre-grasp goals one at a time, keeping what each needs later."""

    def __init__(self, problem: GraspProblem, cspace: ConfigSpace, held: HeldChecks, params: BaselineParams):
        self.problem, self.cspace, self.held, self.params = problem, cspace, held, params
        self.prepared: list[_Prepared] = []
        self.tried = 0
        self.closed = 0
        # where each grasp's preparation ended (PlanStats' failure counters)
        self.ends = dict.fromkeys(("approaches_blocked", "closings_failed", "closings_weak", "lifts_blocked",
                                   "grasp_goals"), 0)

    def pregrasps(self, goals: Iterable[GraspGoal]) -> Iterator[np.ndarray]:
        for goal in goals:
            self.tried += 1
            prepared = self._prepare(goal)
            if prepared is not None:
                self.ends["grasp_goals"] += 1
                self.prepared.append(prepared)
                yield prepared.approach[0]

    def _prepare(self, goal: GraspGoal) -> _Prepared | None:
        problem, params, cspace = self.problem, self.params, self.cspace
        x_grasp = check_configuration(goal.x_grasp, cspace.dim, "x_grasp")
        if not cspace.is_valid(x_grasp):
            self.ends["approaches_blocked"] += 1
            return None
        T = problem.model.tcp_pose(x_grasp)
        z = T[:3, 2]
        retreat = cartesian_path(problem.model, cspace, x_grasp, T[:3, 3] - params.approach_distance * z, z,
                                 params.limits, tolerance=params.position_tolerance,
                                 max_steps=params.approach_steps)
        if retreat is None:
            self.ends["approaches_blocked"] += 1
            return None
        self.closed += 1
        outcome = problem.evaluator.close_and_score(x_grasp)
        if not (outcome.n_contacts >= problem.evaluator.required_contacts and outcome.force_closure):
            self.ends["closings_failed"] += 1
            return None
        if outcome.epsilon < params.min_epsilon:
            self.ends["closings_weak"] += 1
            return None
        lift = outcome.x_closed[None, :]
        space = None if params.lift_height == 0 else self.held.space_for(outcome.x_closed)
        if space is not None:
            lift = lift_path(problem.model, space, outcome.x_closed, height=params.lift_height,
                             direction=params.lift_direction, limits=params.limits,
                             tolerance=params.position_tolerance, max_steps=params.approach_steps)
            if lift is None:
                self.ends["lifts_blocked"] += 1
                return None
        approach = retreat[::-1]
        if outcome.adjustment is not None and len(outcome.adjustment):
            approach = np.vstack([approach, outcome.adjustment])
        return _Prepared(goal=goal, approach=approach, outcome=outcome, lift=lift)


def plan_ranked_rrtconnect(problem: GraspProblem, goals: Iterable[GraspGoal], *, time_limit: float,
                           seed: int, params: BaselineParams | None = None) -> PlanResult:
    """Plan to the best reachable grasp of a ranked, IK-solved grasp sequence (consumed lazily).

    Statuses: SOLVED; NO_GRASP_FOUND when no grasp yields a usable pre-grasp goal; TIMEOUT when
    goals exist but no transit was found in time; START_INVALID; INVALID_INPUT (time limit <= 0,
    wrong shapes); PATH_INVALID if the dense re-check fails.
    """
    params = params or BaselineParams()
    model = problem.model
    names = tuple(model.joint_names)

    def unsolved(status: PlanStatus, message: str, stats: PlanStats | None = None) -> PlanResult:
        log.info("ranked_rrtconnect: %s: %s", status.value, message)
        return PlanResult(status=status, planner="ranked_rrtconnect", joint_names=names,
                          stats=stats or PlanStats(), seed=seed, message=message)

    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        return unsolved(PlanStatus.INVALID_INPUT, f"time_limit: expected a finite number > 0 s, got {time_limit!r}")
    try:
        x_start = check_configuration(problem.x_start, len(model.coordinate_names), "x_start")
    except ValueError as exc:
        return unsolved(PlanStatus.INVALID_INPUT, str(exc))
    cspace = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid,
                         resolution=params.resolution, is_valid_batch=problem.is_valid_batch)
    if not cspace.is_valid(x_start):
        return unsolved(PlanStatus.START_INVALID, "start configuration is outside the limits or in collision")
    held = HeldChecks(cspace, problem)
    preparer = _GoalPreparer(problem, cspace, held, params)
    t0 = time.perf_counter()
    try:
        region = GoalConfigurations(cspace, preparer.pregrasps(goals))
    except ValueError as exc:
        return unsolved(PlanStatus.INVALID_INPUT, str(exc))

    def stats(motion_stats: PlanStats) -> PlanStats:
        return PlanStats(planning_time_s=time.perf_counter() - t0, tree_size=motion_stats.tree_size,
                         collision_checks=cspace.checks + held.total, grasp_hypotheses=preparer.tried,
                         grasps_evaluated=preparer.closed, iterations=motion_stats.iterations, **preparer.ends)

    if not preparer.prepared:
        return unsolved(PlanStatus.NO_GRASP_FOUND, f"none of {preparer.tried} ranked grasps gives a usable "
                        "pre-grasp, grasp and lift", stats(PlanStats()))
    remaining = time_limit - (time.perf_counter() - t0)
    if remaining <= 0:
        return unsolved(PlanStatus.TIMEOUT, "the time limit passed while preparing the first goal", stats(PlanStats()))
    motion = plan_motion(cspace, x_start, region, time_limit=remaining, seed=seed, step_size=params.step_size,
                         max_iterations=params.max_iterations)
    if not motion.solved:
        return unsolved(motion.status, motion.message, stats(motion.stats))
    chosen = preparer.prepared[motion.goal_index]
    if not cspace.path_valid(chosen.approach, cspace.resolution / DENSE_FACTOR):
        return unsolved(PlanStatus.PATH_INVALID, "the approach failed the dense collision re-check",
                        stats(motion.stats))
    q = model.full_q
    outcome = chosen.outcome
    x_grasp = chosen.approach[-1]
    segments = [
        PathSegment("transit", np.array([q(x) for x in motion.waypoints])),
        PathSegment("approach", np.array([q(x) for x in chosen.approach])),
        PathSegment("close", np.array([q(x) for x in close_waypoints(x_grasp, outcome)])),
    ]
    if len(chosen.lift) > 1:
        segments.append(PathSegment("lift", np.array([q(x) for x in chosen.lift]), attached=True))
    grasp = GraspChoice(q_grasp=q(x_grasp), q_closed=q(outcome.x_closed), T_world_tcp=model.tcp_pose(x_grasp),
                        n_contacts=outcome.n_contacts, force_closure=outcome.force_closure,
                        epsilon=outcome.epsilon, score=chosen.goal.score,
                        scores={**chosen.goal.scores, "epsilon_in_scene": outcome.epsilon},
                        **grasp_force_fields(outcome.forces))
    return PlanResult(status=PlanStatus.SOLVED, planner="ranked_rrtconnect", joint_names=names,
                      segments=tuple(segments), grasp=grasp, stats=stats(motion.stats), seed=seed)
