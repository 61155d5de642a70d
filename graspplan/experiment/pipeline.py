"""``graspplan.plan``: scene in, timed and re-checked grasp plan out.

:func:`prepare` loads the scene and builds the planning problem once (bench reuses it over seeds);
:func:`run_planner` runs one planner for one seed, times the plan (toppra transit, ruckig
approach, closing and lift) and re-checks the timed samples for collisions; :func:`plan` does both.

Bad input (unknown planner or scene, wrong types, an unknown pre-shape, a start in collision or
outside the limits, an object out of the arm's reach, a time limit <= 0) raises an
:class:`~graspplan.errors.InputError`; a valid query that finds no plan returns its unsolved
PlanResult (status and message), never a path that collides.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from graspplan.errors import ConfigError, InputError
from graspplan.experiment.config import PLANNERS, ExperimentConfig, load_config
from graspplan.experiment.timed_plan import JointLimits, QValidity, first_collision, joint_limits, time_plan
from graspplan.planning.result import PlanResult, PlanStatus

log = logging.getLogger(__name__)

# toppra's corner rounding is retried this much tighter when the timed transit collides.
_DEVIATION_RETRY_FACTOR = 0.1


@dataclass(frozen=True, eq=False)
class PreparedExperiment:
    """A loaded scene and its planning problem, ready for queries.

    Attributes:
        config: the experiment config.
        scene: the loaded :class:`graspplan.scene.Scene`.
        problem: the :class:`graspplan.planning.problem.GraspProblem` of the scene.
        limits: joint limits for timing.
        ranking: the scene's ranking of the target's grasp set (a LazyRanking, for the baseline; None until
            needed).
        grasp_set: with ``grasps: {source: database}``, the grasps transferred to the target from the
            grasp database (a GraspSet in the target's frame, best first); None otherwise.
    """

    config: ExperimentConfig
    scene: Any
    problem: Any
    limits: JointLimits
    ranking: Any = None
    grasp_set: Any = None


def config_of(config_or_scene) -> tuple[ExperimentConfig, Any]:
    """An ExperimentConfig (and a loaded Scene, if given one) from a config, a config or scene file
    path, or a Scene."""
    from graspplan.scene import Scene
    from graspplan.schema import read_yaml

    if isinstance(config_or_scene, ExperimentConfig):
        return config_or_scene, None
    if isinstance(config_or_scene, Scene):
        return ExperimentConfig(scene=str(config_or_scene.path)), config_or_scene
    if isinstance(config_or_scene, (str, os.PathLike)):
        path = Path(config_or_scene)
        data = read_yaml(path)
        if isinstance(data, dict) and "target" in data:  # a scene file: default experiment
            return ExperimentConfig(scene=str(path.resolve())), None
        return load_config(path), None
    raise InputError(f"expected an ExperimentConfig, a Scene or a YAML path, got {type(config_or_scene).__name__}",
                     field="config_or_scene")


def _check_reach(scene) -> None:
    """InputError when no point of the target is within the arm's sampled reach."""
    import trimesh

    from graspplan.grasps.ranking import reach_model

    robot = scene.robot
    reach = reach_model(robot)
    T = np.asarray(robot.T_world_base, dtype=float)
    p_shoulder = T[:3, :3] @ reach.p_base_shoulder + T[:3, 3]
    closest, distance, _ = trimesh.proximity.closest_point(scene.target.mesh_world, p_shoulder[None, :])
    if float(distance[0]) > reach.radius:
        raise InputError(f"object '{scene.target.name}' is out of reach: its nearest point is {distance[0]:.3f} m "
                         f"from the shoulder, robot '{robot.name}' reaches {reach.radius:.3f} m",
                         source=scene.path, field="target.pose")


def _check_start(scene, problem) -> None:
    """InputError when the start (with the planner's pre-shape) is outside the limits or collides."""
    q = problem.model.full_q(problem.x_start)
    if np.any(q < scene.robot.lower) or np.any(q > scene.robot.upper):
        raise InputError("start configuration is outside the joint limits", source=scene.path, field="q_start")
    if scene.collision.in_collision(q):
        pairs = ", ".join(f"{a}-{b}" for a, b in scene.collision.colliding_pairs(q))
        raise InputError(f"start configuration (with the hand pre-shape) is in collision: {pairs}",
                         source=scene.path, field="q_start")


def prepare(config: ExperimentConfig, scene=None, *, robot: str | None = None, scene_file: str | None = None,
            planner: str | None = None, cache_dir: str | os.PathLike | None = None) -> PreparedExperiment:
    """Load the scene of ``config`` (or use ``scene``), build and check the planning problem.

    Args:
        config: the experiment config.
        scene: an already loaded Scene to use instead of the config's.
        robot, scene_file: override the config's robot and scene (bench sweeps).
        planner: the planner that will run ("ranked_rrtconnect" also ranks the grasp set here).
        cache_dir: grasp-set cache directory (default ``$GRASPPLAN_CACHE`` or ~/.cache/graspplan).
    """
    from graspplan.experiment.config import scene_path
    from graspplan.planning.scene_problem import problem_from_scene
    from graspplan.scene import load_scene

    source = config.source
    if scene is None:
        path = scene_path(scene_file or config.scene, source)
        log.info("loading scene %s", path)
        scene = load_scene(path, robot=robot if robot is not None else config.robot)
    grasp_set = _database_grasps(config, scene) if config.grasps.source == "database" else None
    hypotheses = None if grasp_set is None else np.asarray(scene.target.T_world_obj, float) @ grasp_set.T_obj_tcp
    try:
        problem = problem_from_scene(
            scene, preshape=config.planner.preshape, lift=config.lift_height > 0, grasp_hypotheses=hypotheses,
            weights=config.ranking.weights, clearance_scale=config.ranking.clearance_scale,
            contact_model=None if config.synthesis.contact_model == "auto" else config.synthesis.contact_model)
    except InputError as exc:
        if exc.field == "preshape":
            raise ConfigError(f"{exc.message} (hand '{scene.hand.name}')", source=source,
                              field="planner.preshape") from None
        raise
    _check_start(scene, problem)
    _check_reach(scene)
    prepared = PreparedExperiment(config, scene, problem, joint_limits(scene.robot, config.timing, source),
                                  grasp_set=grasp_set)
    if planner == "ranked_rrtconnect":
        return with_ranking(prepared, cache_dir)
    return with_grasp_prior(prepared, cache_dir) if planner == "grasp_rrt" else prepared


def _database_grasps(config: ExperimentConfig, scene):
    """The grasps the config's grasp database transfers to the scene's target (its friction and
    centre of mass), for the scene's robot: a GraspSet in the target's frame, best first."""
    from graspplan.db import GraspDatabase
    from graspplan.grasps import ObjectModel

    with GraspDatabase(config.grasps.db) as db:
        result = db.query(ObjectModel.from_scene_object(scene.target), scene.robot.name, k=config.grasps.k,
                          grasps_per_object=config.grasps.grasps_per_object)
    log.info("grasp database %s: %d of %d transferred grasps in force closure on '%s'", config.grasps.db,
             result.n_force_closure, result.n_candidates, scene.target.name)
    return result.grasp_set


def with_ranking(prepared: PreparedExperiment, cache_dir: str | os.PathLike | None = None) -> PreparedExperiment:
    """``prepared`` with the ranking of its target's grasp set (what the baseline plans to): the
    database's transferred grasps, or the synthesised set, built (or read from the grasp-set cache
    ``cache_dir``), if it has none yet."""
    if prepared.ranking is not None:
        return prepared
    return dataclasses.replace(prepared, ranking=_ranking(prepared.config, prepared.scene, cache_dir,
                                                          prepared.grasp_set))


def with_grasp_prior(prepared: PreparedExperiment, cache_dir: str | os.PathLike | None = None) -> PreparedExperiment:
    """``prepared`` with Grasp-RRT's grasp prior in its problem (the best collision-free grasps of
    the target's grasp set, :func:`graspplan.planning.scene_problem.grasp_prior`), built (the set
    read from the grasp-set cache ``cache_dir``) if it has none yet; unchanged when the planner's
    ``p_prior`` is 0."""
    from graspplan.planning.scene_problem import grasp_prior

    if prepared.problem.grasp_prior is not None or prepared.config.grasp_rrt_params().p_prior == 0:
        return prepared
    grasp_set = prepared.grasp_set if prepared.grasp_set is not None else _grasp_set(prepared.config, prepared.scene,
                                                                                      cache_dir)
    prior = grasp_prior(grasp_set, prepared.scene, prepared.config.ranking)
    return dataclasses.replace(prepared, problem=dataclasses.replace(prepared.problem, grasp_prior=prior))


def _grasp_set(config: ExperimentConfig, scene, cache_dir):
    from graspplan.grasps import ObjectModel, get_grasp_set

    return get_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), config.synthesis,
                         cache_dir=cache_dir, workers=1).grasp_set


def _ranking(config: ExperimentConfig, scene, cache_dir, grasp_set=None):
    from graspplan.grasps import LazyRanking

    if grasp_set is None:
        grasp_set = _grasp_set(config, scene, cache_dir)
    return LazyRanking(grasp_set, scene, config.ranking)  # scored as the planner pulls goals


def _check_query(planner: str, seed, time_limit) -> None:
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r}; available planners: {', '.join(PLANNERS)}", field="planner")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"expected an integer >= 0, got {seed!r}", field="seed")
    if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) or not (
            math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"expected a finite number of seconds > 0, got {time_limit!r}", field="time_limit")


def segment_validity(prepared: PreparedExperiment, result: PlanResult) -> dict[str, QValidity]:
    """The collision test of each segment of a solved plan, over full joint vectors (m, n_dof)."""
    scene, problem = prepared.scene, prepared.problem
    x_of = problem.model.x_of
    world = scene.collision

    def free(Q: np.ndarray) -> np.ndarray:
        return ~world.in_collision_batch(Q)

    def closing(Q: np.ndarray) -> np.ndarray:  # the fingers may touch the object, nothing else may
        ok = free(Q)
        if problem.touches_target is not None:
            for k in np.flatnonzero(~ok):
                ok[k] = bool(problem.touches_target(x_of(Q[k])))
        return ok

    validity = {"transit": free, "approach": free, "close": closing}
    if result.grasp is not None and problem.held_validity is not None:
        held = problem.held_validity(x_of(result.grasp.q_closed))
        validity["lift"] = lambda Q: np.array([bool(held(x_of(q))) for q in Q], dtype=bool)
    return validity


def run_planner(prepared: PreparedExperiment, planner: str | None = None, *, seed: int | None = None,
                time_limit: float | None = None) -> PlanResult:
    """One query on a prepared experiment: plan, time, re-check. Defaults come from the config."""
    from graspplan.planning.baseline import plan_ranked_rrtconnect
    from graspplan.planning.grasp_rrt import plan_grasp_rrt
    from graspplan.planning.scene_problem import ranked_goals

    config = prepared.config
    planner = config.planner.name if planner is None else planner
    seed = config.seed if seed is None else seed
    time_limit = config.time_limit if time_limit is None else time_limit
    _check_query(planner, seed, time_limit)
    seed = int(seed)
    log.info("planning with %s, seed %d, time limit %g s", planner, seed, time_limit)
    if planner == "grasp_rrt":
        prepared = with_grasp_prior(prepared)
        result = plan_grasp_rrt(prepared.problem, time_limit=time_limit, seed=seed, params=config.grasp_rrt_params())
    else:
        ranking = prepared.ranking
        if ranking is None:
            ranking = _ranking(config, prepared.scene, None, prepared.grasp_set)
        result = plan_ranked_rrtconnect(prepared.problem, ranked_goals(ranking, prepared.problem.model),
                                        time_limit=time_limit, seed=seed, params=config.baseline_params())
        result = _with_ranking_failures(result, ranking)
    # prepare() already refuses such queries; a planner that still finds them bad reports bad input
    if result.status is PlanStatus.START_INVALID:
        raise InputError(result.message, source=prepared.scene.path, field="q_start")
    if result.status is PlanStatus.INVALID_INPUT:
        raise InputError(result.message, field=planner)
    if not result.solved:
        return result
    return _timed(prepared, result)


def _with_ranking_failures(result: PlanResult, ranking) -> PlanResult:
    """The baseline's failure counters with the grasps the ranking already dropped: a hand in
    collision at the grasp or on its approach counts as a blocked approach, a grasp out of reach or
    without IK as unreachable (the planner itself only sees the grasps that passed). With a lazy
    ranking, IK failures count for the grasps it refined while the planner pulled goals (all of
    them when the ranking ran empty); nothing more is scored for the count."""
    counts = ranking.status_counts()  # a lazy ranking: the IK failures of the grasps the planner pulled
    blocked = counts.get("hand_in_collision", 0)
    unreachable = counts.get("out_of_reach", 0) + counts.get("no_ik", 0)
    stats = dataclasses.replace(result.stats, approaches_blocked=result.stats.approaches_blocked + blocked,
                                approaches_unreachable=result.stats.approaches_unreachable + unreachable)
    return dataclasses.replace(result, stats=stats)


def _timed(prepared: PreparedExperiment, result: PlanResult) -> PlanResult:
    log.info("solved in %.3f s; timing the plan", result.stats.planning_time_s)
    validity = segment_validity(prepared, result)
    limits = prepared.limits
    for _ in range(2):
        try:
            trajectory = time_plan(result, validity, limits)
        except InputError as exc:  # limits that make the motion too long to sample (see graspplan.timing)
            if exc.source != "timing":
                raise
            raise ConfigError(exc.message, source=prepared.config.source, field="timing") from None
        hit = first_collision(trajectory, validity)
        if hit is None:
            return dataclasses.replace(result, trajectory=trajectory)
        log.info("timed %s collides at t = %.3f s; tightening the corner rounding", *hit)
        limits = dataclasses.replace(limits, max_deviation=limits.max_deviation * _DEVIATION_RETRY_FACTOR)
    label, t = hit
    return PlanResult(status=PlanStatus.PATH_INVALID, planner=result.planner, joint_names=result.joint_names,
                      stats=result.stats, seed=result.seed,
                      message=f"the timed trajectory collides in its {label} segment at t = {t:.3f} s")


def plan(config_or_scene, planner: str | None = None, *, seed: int | None = None,
         time_limit: float | None = None, cache_dir: str | os.PathLike | None = None) -> PlanResult:
    """Plan a grasp of the scene's target: a collision-free, timed motion to a force-closure grasp.

    Args:
        config_or_scene: an :class:`~graspplan.experiment.config.ExperimentConfig`, a path to an
            experiment config or a scene YAML file, or a loaded :class:`graspplan.scene.Scene`
            (default experiment settings).
        planner: "grasp_rrt" or "ranked_rrtconnect"; None: the config's.
        seed: integer >= 0; None: the config's. The same config and seed give the same plan
            as long as the planner finishes before its time limit (an iteration budget,
            ``planner.<name>.max_iterations``, ends a search independently of the machine's speed).
        time_limit: planning budget [s] > 0; None: the config's.
        cache_dir: grasp-set cache for the baseline.

    Returns:
        The PlanResult; when solved, its ``trajectory`` holds the timed motion (segments transit,
        approach, close, lift), collision-checked sample by sample.

    Raises:
        InputError: bad input (see the module docstring).
    """
    config, scene = config_of(config_or_scene)
    name = config.planner.name if planner is None else planner
    _check_query(name, config.seed if seed is None else seed, config.time_limit if time_limit is None else time_limit)
    prepared = prepare(config, scene, planner=name, cache_dir=cache_dir)
    return run_planner(prepared, name, seed=seed, time_limit=time_limit)
