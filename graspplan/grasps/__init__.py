"""Grasp synthesis, precomputed (cached) grasp sets and their ranking in a scene.

>>> cached = get_grasp_set(scene.robot, ObjectModel.from_scene_object(scene.target), SynthesisParams())
>>> ranking = rank_grasps(cached.grasp_set, scene, RankingParams())
>>> best = ranking.valid[0]          # RankedGrasp: scores, T_world_tcp, IK configuration q
>>> best = next(LazyRanking(cached.grasp_set, scene, RankingParams()).valid)  # the same, scoring few grasps
"""

from graspplan.grasps.cache import CachedGraspSet, resolve_cache_dir
from graspplan.grasps.finger_forces import FingerForces, finger_forces, squeeze_effort
from graspplan.grasps.fingertip import FingertipParams, fingertip_grasp_set
from graspplan.grasps.grasp_set import Grasp, GraspContact, GraspSet
from graspplan.grasps.params import RankingParams, RankingWeights, SynthesisParams
from graspplan.grasps.ranking import GraspCheck, LazyRanking, RankedGrasp, Ranking, check_grasp, rank_grasps
from graspplan.grasps.synthesis import ObjectModel, build_grasp_set, get_grasp_set

__all__ = [
    "CachedGraspSet",
    "FingerForces",
    "FingertipParams",
    "Grasp",
    "GraspCheck",
    "GraspContact",
    "GraspSet",
    "LazyRanking",
    "ObjectModel",
    "RankedGrasp",
    "Ranking",
    "RankingParams",
    "RankingWeights",
    "SynthesisParams",
    "build_grasp_set",
    "check_grasp",
    "finger_forces",
    "fingertip_grasp_set",
    "get_grasp_set",
    "rank_grasps",
    "resolve_cache_dir",
    "squeeze_effort",
]
