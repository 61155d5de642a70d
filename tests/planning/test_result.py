import json

import numpy as np
import pytest

from graspplan.planning.result import GraspChoice, PathSegment, PlanResult, PlanStats, PlanStatus


def solved_result() -> PlanResult:
    transit = PathSegment("transit", [[0.0, 0.0], [1.0, 0.0]])
    approach = PathSegment("approach", [[1.0, 0.0], [1.0, 2.0]])
    grasp = GraspChoice(q_grasp=[1.0, 2.0], q_closed=[1.0, 2.5], T_world_tcp=np.eye(4), n_contacts=3,
                        force_closure=True, epsilon=0.12, score=0.5, scores={"quality": 0.12})
    return PlanResult(status=PlanStatus.SOLVED, planner="grasp_rrt", joint_names=("a", "b"),
                      segments=(transit, approach), grasp=grasp,
                      stats=PlanStats(planning_time_s=0.25, tree_size=40, collision_checks=900,
                                      grasp_hypotheses=7, grasps_evaluated=3, iterations=50),
                      seed=3)


def test_round_trip_through_json_is_exact():
    result = solved_result()
    back = PlanResult.from_dict(json.loads(json.dumps(result.to_dict())))
    assert back.to_dict() == result.to_dict()
    assert back.status is PlanStatus.SOLVED
    np.testing.assert_array_equal(back.path, result.path)


def test_path_joins_segments_once_at_shared_boundaries():
    result = solved_result()
    np.testing.assert_array_equal(result.path, [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    assert result.segment("approach").length == pytest.approx(2.0)
    with pytest.raises(KeyError, match="segments present: transit, approach"):
        result.segment("lift")


def test_solved_needs_a_path_and_unsolved_has_none():
    with pytest.raises(ValueError, match="solved plan needs a path"):
        PlanResult(status=PlanStatus.SOLVED, planner="x", joint_names=("a",))
    with pytest.raises(ValueError, match="solved plan needs a path"):
        PlanResult(status=PlanStatus.TIMEOUT, planner="x", joint_names=("a",),
                   segments=(PathSegment("transit", [[0.0]]),))


def test_waypoint_columns_must_match_joint_names():
    with pytest.raises(ValueError, match="3 columns, expected 2"):
        PlanResult(status=PlanStatus.SOLVED, planner="x", joint_names=("a", "b"),
                   segments=(PathSegment("transit", np.zeros((2, 3))),))


def test_segment_name_is_checked_and_waypoints_are_read_only():
    with pytest.raises(ValueError, match="expected one of transit, approach, close, lift"):
        PathSegment("retreat", [[0.0]])
    segment = PathSegment("lift", [[0.0], [1.0]], attached=True)
    with pytest.raises(ValueError):
        segment.waypoints[0, 0] = 5.0
