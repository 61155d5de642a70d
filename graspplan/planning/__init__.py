"""Motion and grasp planning on OMPL: configuration space, RRTConnect, GraspRRT and the baseline.

OMPL writes its log to stderr itself (its Python bindings cannot route it to ``logging``); importing
this package lowers it to errors only, as its warnings ("skipping invalid goal state") are routine
for a lazily sampled goal region. Call :func:`quiet_ompl` to change it.
"""

from graspplan.planning.ompl_setup import quiet_ompl, seed_ompl

quiet_ompl("error")

from graspplan.planning.baseline import BaselineParams, GraspGoal, plan_ranked_rrtconnect  # noqa: E402
from graspplan.planning.cartesian import StepLimits  # noqa: E402
from graspplan.planning.grasp_rrt import GraspRRT, GraspRRTParams, plan_grasp_rrt  # noqa: E402
from graspplan.planning.motion import GoalConfigurations, MotionPlan, plan_motion  # noqa: E402
from graspplan.planning.problem import GraspOutcome, GraspPrior, GraspProblem  # noqa: E402
from graspplan.planning.result import GraspChoice, PathSegment, PlanResult, PlanStats, PlanStatus  # noqa: E402
from graspplan.planning.scene_problem import problem_from_scene, ranked_goals  # noqa: E402
from graspplan.planning.space import ConfigSpace  # noqa: E402

__all__ = [
    "BaselineParams",
    "ConfigSpace",
    "GoalConfigurations",
    "GraspChoice",
    "GraspGoal",
    "GraspOutcome",
    "GraspPrior",
    "GraspProblem",
    "GraspRRT",
    "GraspRRTParams",
    "MotionPlan",
    "PathSegment",
    "PlanResult",
    "PlanStats",
    "PlanStatus",
    "StepLimits",
    "plan_grasp_rrt",
    "plan_motion",
    "plan_ranked_rrtconnect",
    "problem_from_scene",
    "quiet_ompl",
    "ranked_goals",
    "seed_ompl",
]
