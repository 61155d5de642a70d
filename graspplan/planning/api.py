"""One call from a scene to a plan: :func:`plan` with either planner.

``plan(scene_or_path, planner="grasp_rrt" | "ranked_rrtconnect", seed=..., time_limit=...)``
returns a :class:`~graspplan.planning.result.PlanResult`, deterministic under ``seed``. Bad values
(a time limit <= 0, a start in collision or outside the limits) come back as a status; an unknown
planner name or pre-shape raises :class:`~graspplan.errors.InputError` naming the choices.
"""

from __future__ import annotations

import logging
import os

from graspplan.errors import InputError
from graspplan.planning.baseline import BaselineParams, plan_ranked_rrtconnect
from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt
from graspplan.planning.result import PlanResult
from graspplan.planning.scene_problem import problem_from_scene, ranked_goals

log = logging.getLogger(__name__)

PLANNERS = ("grasp_rrt", "ranked_rrtconnect")


def default_preshape(hand) -> str:
    """The pre-shape the arm moves with: "spherical" for a hand that has it (the three-finger hand
    closes around objects from it), else "open"."""
    return "spherical" if "spherical" in hand.preshapes else "open"


def plan(
    scene_or_path,
    planner: str = "grasp_rrt",
    *,
    seed: int = 0,
    time_limit: float = 5.0,
    robot: str | None = None,
    preshape: str | None = None,
    params: GraspRRTParams | BaselineParams | None = None,
    synthesis=None,
    ranking=None,
    cache_dir: str | os.PathLike | None = None,
) -> PlanResult:
    """Plan a grasp and the motion to it, then the lift.

    Args:
        scene_or_path: a loaded :class:`graspplan.scene.Scene` or a scene YAML file.
        planner: "grasp_rrt" (Grasp-RRT) or "ranked_rrtconnect" (ranked grasp set + IK + RRTConnect).
        seed: seeds every random choice (OMPL's included).
        time_limit: planning budget, s (the baseline's grasp-set synthesis and ranking come before
            it and are not counted; the grasp set is cached on disk).
        robot: a registered robot overriding the scene file's (only with a path).
        preshape: the hand pre-shape during the motion; None: :func:`default_preshape`.
        params: planner parameters (:class:`GraspRRTParams` or :class:`BaselineParams`).
        synthesis, ranking: :class:`graspplan.grasps.params.SynthesisParams` /
            ``RankingParams`` for the baseline's grasp set (defaults if None; the ranking seed is
            replaced by ``seed``).
        cache_dir: grasp-set cache directory (None: graspplan's default).

    Raises:
        InputError: unknown planner or pre-shape, parameters of the other planner.
        ConfigError, SceneError, RobotError: from loading the scene.
    """
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r}; available: {', '.join(PLANNERS)}", field="planner")
    expected = GraspRRTParams if planner == "grasp_rrt" else BaselineParams
    if params is not None and not isinstance(params, expected):
        raise InputError(f"planner {planner!r} takes {expected.__name__}, got {type(params).__name__}",
                         field="params")
    scene = _scene(scene_or_path, robot)
    problem = problem_from_scene(scene, preshape=preshape or default_preshape(scene.hand))
    if planner == "grasp_rrt":
        return plan_grasp_rrt(problem, time_limit=time_limit, seed=seed, params=params)
    ranked = _ranking(scene, seed, synthesis, ranking, cache_dir)
    return plan_ranked_rrtconnect(problem, ranked_goals(ranked, problem.model), time_limit=time_limit, seed=seed,
                                  params=params)


def _scene(scene_or_path, robot: str | None):
    from graspplan.scene import Scene, load_scene

    if isinstance(scene_or_path, Scene):
        if robot is not None and robot != scene_or_path.robot.name:
            raise InputError(f"robot {robot!r} given with a scene already loaded for {scene_or_path.robot.name!r}",
                             field="robot")
        return scene_or_path
    return load_scene(scene_or_path, robot=robot)


def _ranking(scene, seed: int, synthesis, ranking, cache_dir):
    from graspplan.grasps.params import RankingParams, SynthesisParams
    from graspplan.grasps.ranking import rank_grasps
    from graspplan.grasps.synthesis import ObjectModel, get_grasp_set

    cached = get_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), synthesis or SynthesisParams(),
                           cache_dir=cache_dir)
    log.info("grasp set: %d grasps (%s)", len(cached.grasp_set), "cached" if cached.hit else "built")
    params = (ranking or RankingParams()).model_copy(update={"seed": seed})
    return rank_grasps(cached.grasp_set, scene, params)


__all__ = ["PLANNERS", "default_preshape", "plan"]
