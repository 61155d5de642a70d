"""The planners' Protocols on a real robot in a shipped scene (tabletop clutter, three-finger hand)."""

from pathlib import Path

import numpy as np
import pytest

import graspplan
from graspplan.planning.motion import plan_motion
from graspplan.planning.result import PlanStatus
from graspplan.planning.scene_problem import problem_from_scene, required_contacts
from graspplan.planning.space import ConfigSpace

SCENE = Path(__file__).resolve().parents[2] / "envs" / "scenes" / "tabletop_clutter.yaml"
# Searches end at a plan or after an iteration budget, never at the clock (NO_CLOCK is never reached).
MAX_ITERATIONS = 3000
NO_CLOCK = 300.0


@pytest.fixture(scope="module")
def scene():
    return graspplan.load_scene(SCENE, robot="panda_barrett")


@pytest.fixture(scope="module")
def problem(scene):
    return problem_from_scene(scene, preshape="spherical")


def test_planning_coordinates_expand_to_the_full_joint_vector_and_back(scene, problem):
    model = problem.model
    assert model.coordinate_names[: model.n_arm] == tuple(scene.robot.joint_names[i] for i in scene.robot.arm_indices)
    assert len(model.coordinate_names) == model.n_arm + scene.hand.n_actuated
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(model.lower[: model.n_arm], model.upper[: model.n_arm]), [0.5, 1.0, 2.0, 0.3]])
    q = model.full_q(x)
    assert q.shape == (scene.robot.n_dof,)
    np.testing.assert_allclose(model.x_of(q), x, atol=1e-9)
    joint = dict(zip(scene.robot.joint_names, q))
    for i in range(model.n_arm):
        assert joint[f"panda_joint{i + 1}"] == x[i]
    # the hand's joints from (spread, f1, f2, f3) as the BH8 spec couples them: both spread joints
    # follow the spread, each distal joint 48/140 of its proximal one
    assert joint["bh_f1_spread_joint"] == joint["bh_f2_spread_joint"] == 0.5
    for finger, flex in ((1, 1.0), (2, 2.0), (3, 0.3)):
        assert joint[f"bh_f{finger}_prox_joint"] == flex
        assert joint[f"bh_f{finger}_dist_joint"] == pytest.approx(flex * 48 / 140, rel=1e-5)
    # the tcp, 12 cm along the palm's z axis (the robot spec), where pybullet puts the palm
    T_world_palm = scene.robot.pybullet_link_transforms(q)[scene.robot.link_index("bh_palm")]
    T_palm_tcp = np.eye(4)
    T_palm_tcp[2, 3] = 0.12
    np.testing.assert_allclose(model.tcp_pose(x), T_world_palm @ T_palm_tcp, atol=1e-6)


def test_tcp_jacobian_matches_finite_differences(problem):
    model = problem.model
    x = problem.x_start + 0.1
    J = model.tcp_jacobian(x)
    eps = 1e-6
    for i in range(model.n_arm):
        dx = np.zeros_like(x)
        dx[i] = eps
        dp = (model.tcp_pose(x + dx)[:3, 3] - model.tcp_pose(x - dx)[:3, 3]) / (2 * eps)
        np.testing.assert_allclose(J[:3, i], dp, atol=1e-6)


def test_target_closest_point_is_on_the_mesh_and_nearer_than_its_vertices(scene, problem):
    p = problem.target.center + np.array([0.0, 0.0, 0.3])
    c = problem.target.closest_point(p)
    mesh = scene.target.mesh_world
    assert np.linalg.norm(c - p) <= np.min(np.linalg.norm(mesh.vertices - p, axis=1)) + 1e-9
    assert abs(mesh.nearest.signed_distance(c[None])[0]) < 1e-6


def test_start_is_valid_and_the_preshape_is_applied(scene, problem):
    assert problem.is_valid(problem.x_start)
    np.testing.assert_allclose(problem.x_start[problem.model.n_arm :], scene.hand.preshapes["spherical"])
    assert problem.evaluator.required_contacts == required_contacts(scene.hand) == 3


def _hand_above_the_mug(scene, problem, height: float, aside: float) -> np.ndarray:
    """Planning coordinates with the tcp ``height`` above the mug's centre and ``aside`` towards +y
    [m], approaching straight down, the hand pre-shaped (spherical)."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = problem.target.center + np.array([0.0, aside, height])
    q = scene.robot.ik(T, rng=np.random.default_rng(1), q_seed=scene.q_start,
                       q_hand=scene.hand.expand(scene.hand.preshapes["spherical"]))
    return problem.model.x_of(q)


@pytest.mark.parametrize("height, aside, touching, arrived", [
    (0.075, 0.04, {("bh_f1_dist", "mug"), ("bh_f1_prox", "mug")}, True),  # one finger on the mug's side
    (0.05, 0.0, {("bh_f1_dist", "table"), ("bh_f2_dist", "table"), ("bh_f3_dist", "table")}, False),  # fingertips in the table
    (0.05, 0.04, {("bh_f1_dist", "mug"), ("bh_f1_prox", "mug"), ("bh_f1_dist", "table"), ("bh_f2_dist", "table"),
                  ("bh_f3_dist", "table")}, False),  # on the mug, but in the table too
])
def test_touching_the_target_only_with_the_hand_counts_as_arrival(scene, problem, height, aside, touching, arrived):
    x = _hand_above_the_mug(scene, problem, height, aside)
    assert set(scene.collision.colliding_pairs(problem.model.full_q(x))) == touching  # the situation named
    assert problem.touches_target(x) is arrived


def test_a_collision_free_configuration_touches_nothing(problem):
    assert problem.is_valid(problem.x_start)
    assert problem.touches_target(problem.x_start) is False


def test_rrtconnect_motion_on_the_real_scene_is_densely_collision_free(scene, problem):
    model = problem.model
    space = ConfigSpace(model.coordinate_names, model.lower, model.upper, problem.is_valid, resolution=0.05)
    goal = problem.x_start.copy()
    goal[0] += 1.2  # swing the arm to the side, past the clutter
    goal[1] += 0.5
    assert problem.is_valid(goal)
    plan = plan_motion(space, problem.x_start, goal, time_limit=NO_CLOCK, seed=0, max_iterations=MAX_ITERATIONS)
    assert plan.status is PlanStatus.SOLVED, plan.message
    np.testing.assert_allclose(plan.waypoints[-1], goal, atol=1e-9)
    world = scene.collision
    for a, b in zip(plan.waypoints[:-1], plan.waypoints[1:]):
        k = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.005)))
        for t in np.linspace(0.0, 1.0, k):
            assert not world.in_collision(model.full_q(a + t * (b - a)))


def test_batched_validity_agrees_with_single_checks(problem):
    model = problem.model
    rng = np.random.default_rng(2)
    X = problem.x_start + rng.normal(scale=0.6, size=(40, len(problem.x_start)))
    X = np.clip(X, model.lower, model.upper)
    np.testing.assert_allclose(model.full_q_batch(X), [model.full_q(x) for x in X])
    single = np.array([problem.is_valid(x) for x in X])
    assert 0 < single.sum() < len(X)  # both outcomes occur
    np.testing.assert_array_equal(problem.is_valid_batch(X), single)


def hull_epsilon(scene, result) -> float:
    """Ferrari-Canny epsilon (L1) of the hand's contacts closing at the plan's grasp: the distance
    from the origin to the nearest facet of scipy's convex hull of their primitive wrenches."""
    from scipy.spatial import ConvexHull

    from graspplan.experiment.outputs import grasp_contacts
    from graspplan.grasp import primitive_wrenches

    target = scene.target
    T = np.asarray(target.T_world_obj)
    com = T[:3, :3] @ target.center_of_mass + T[:3, 3]
    contacts = [c.to_grasp_contact("point_friction", friction=target.friction) for c in grasp_contacts(scene, result)]
    wrenches = primitive_wrenches(contacts, center_of_mass=com,
                                  torque_scale=np.max(np.linalg.norm(target.mesh.vertices - target.center_of_mass, axis=1)))
    offsets = ConvexHull(wrenches).equations[:, -1]  # n.w + offset <= 0 inside, n unit
    return float(-offsets.max()) if offsets.max() < 0 else 0.0


def test_grasp_rrt_grasps_the_mug_with_a_densely_collision_free_plan(scene, problem):
    from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt

    params = GraspRRTParams(aim="center", random_roll=True, grasp_distance=0.06, resolution=0.04,
                            max_iterations=MAX_ITERATIONS)
    result = plan_grasp_rrt(problem, time_limit=NO_CLOCK, seed=2, params=params)
    assert result.status is PlanStatus.SOLVED, result.message
    assert [s.name for s in result.segments] == ["transit", "approach", "close", "lift"]
    grasp = result.grasp
    assert grasp.force_closure and grasp.n_contacts >= 3
    # its epsilon is the Ferrari-Canny measure of the contacts the hand closes on at q_grasp,
    # measured here on scipy's own hull of their primitive wrenches
    assert grasp.epsilon == pytest.approx(hull_epsilon(scene, result), rel=1e-6)
    world = scene.collision
    for name in ("transit", "approach"):
        waypoints = result.segment(name).waypoints
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            k = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.005)))
            assert not world.in_collision_batch(a + np.linspace(0.0, 1.0, k)[:, None] * (b - a)).any()
    # The lift, re-checked with the mug attached where the closed hand holds it.
    held = problem.held_validity(problem.model.x_of(grasp.q_closed))
    lift = result.segment("lift").waypoints
    assert all(held(problem.model.x_of(q)) for q in lift)
    p0 = scene.robot.tool_pose(lift[0])[:3, 3]
    p1 = scene.robot.tool_pose(lift[-1])[:3, 3]
    np.testing.assert_allclose(p1 - p0, [0.0, 0.0, params.lift_height], atol=2e-3)


def top_down_goal(scene, problem, roll: float, height: float):
    """IK of the tcp `height` above the mug's centre, approaching straight down, hand pre-shaped."""
    from graspplan.planning.baseline import GraspGoal

    c, s = np.cos(roll), np.sin(roll)
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0]) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = problem.target.center + np.array([0.0, 0.0, height])
    u = scene.hand.preshapes["spherical"]
    q = scene.robot.ik(T, rng=np.random.default_rng(0), q_seed=scene.q_start, q_hand=scene.hand.expand(u))
    return GraspGoal(x_grasp=problem.model.x_of(q), score=1.0)


def test_baseline_plans_to_an_ik_goal_with_a_straight_approach(scene, problem):
    from graspplan.planning.baseline import BaselineParams, plan_ranked_rrtconnect

    params = BaselineParams(resolution=0.04, approach_distance=0.08, max_iterations=MAX_ITERATIONS)
    goals = [top_down_goal(scene, problem, roll, 0.09) for roll in (0.0, 0.8)]
    result = plan_ranked_rrtconnect(problem, goals, time_limit=NO_CLOCK, seed=0, params=params)
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.grasp.force_closure and result.grasp.n_contacts >= 3
    approach = result.segment("approach").waypoints
    p = np.array([scene.robot.tool_pose(q)[:3, 3] for q in approach])
    np.testing.assert_allclose(p[-1] - p[0], [0.0, 0.0, -0.08], atol=2e-3)  # straight down
    world = scene.collision
    for name in ("transit", "approach"):
        waypoints = result.segment(name).waypoints
        for a, b in zip(waypoints[:-1], waypoints[1:]):
            k = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.005)))
            assert not world.in_collision_batch(a + np.linspace(0.0, 1.0, k)[:, None] * (b - a)).any()


@pytest.mark.parametrize("offset", [0.006, 0.0035, 0.0085])
def test_parallel_jaw_grasp_is_centred_until_both_jaws_touch(offset):
    """From any offset, the centred closing keeps both jaws (both touch only within the contact
    resolution of each other, and the arm reaches the centred pose to a tolerance)."""
    gripper_scene = graspplan.load_scene(SCENE, robot="panda_gripper")
    problem = problem_from_scene(gripper_scene, preshape="open", lift=False)
    model, hand = problem.model, gripper_scene.hand
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # from above
    T[:3, 3] = problem.target.center + np.array([0.0, 0.0, 0.04]) + offset * T[:3, 1]  # off centre
    q = gripper_scene.robot.ik(T, rng=np.random.default_rng(0), q_seed=gripper_scene.q_start,
                               q_hand=hand.expand(hand.preshapes["open"]))
    x = model.x_of(q)
    assert problem.is_valid(x)
    T_world_obj = np.asarray(gripper_scene.target.T_world_obj)
    assert len(hand.close_until_contact(model.palm_pose(x), x[model.n_arm :], gripper_scene.target.mesh,
                                        T_world_obj).contacts) == 1
    outcome = problem.evaluator.close_and_score(x)
    assert outcome.n_contacts == 2 and outcome.force_closure
    assert len(outcome.adjustment) >= 1
    assert all(problem.is_valid(x_adj) for x_adj in outcome.adjustment)
    # The palm moved along the jaw axis only, by about the offset.
    shift = model.tcp_pose(outcome.adjustment[-1])[:3, 3] - model.tcp_pose(x)[:3, 3]
    assert offset / 3 < np.linalg.norm(shift) < 2 * offset
    assert abs(np.dot(shift, T[:3, 2])) < 1e-3


def test_the_centred_closing_keeps_both_jaws_where_they_touch_within_the_resolution():
    """Grasp-RRT's first hypothesis on the tabletop (gripper, seed 3): centred, both jaws touch only
    within the contact resolution of each other, and closing again where the arm ended (1e-5 m
    off) found one jaw only, and the grasp was lost."""
    gripper_scene = graspplan.load_scene(SCENE, robot="panda_gripper")
    problem = problem_from_scene(gripper_scene, preshape="open", lift=False)
    x = np.array([0.3399544815290623, 0.3462262664628877, -0.38051222320034966, -2.6139916424591285,
                  -0.3924145040623913, 3.2967613262711435, -1.7915012001164132, 0.04])
    outcome = problem.evaluator.close_and_score(x)
    assert len(outcome.adjustment) >= 1
    assert outcome.n_contacts == 2 and outcome.force_closure


BOX_SCENE = Path(__file__).resolve().parents[1] / "sim" / "box_on_table.yaml"


def _top_grasp(scene, problem, preshape):
    """Planning coordinates with the hand above the box (tcp 2 cm below its top, straight down) in
    ``preshape``, by IK from the scene's start."""
    hand = scene.hand
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = np.asarray(scene.target.T_world_obj)[:3, 3] + [0.0, 0.0, 0.04]
    q = scene.robot.ik(T, rng=np.random.default_rng(0), q_seed=scene.q_start,
                       q_hand=hand.expand(hand.preshapes[preshape]))
    x = problem.model.x_of(q)
    assert problem.is_valid(x)
    return x


def test_a_grasp_needing_more_torque_than_the_fingers_have_is_rejected():
    """The Salisbury hand closes on the box from above; the grasp holds the 0.2 kg box within the
    actuators' limits, and the same grasp of the same box weighing 20 kg needs more than the
    fingers' joint torques give: rejected, though its contacts are in force closure."""
    import dataclasses

    scene = graspplan.load_scene(BOX_SCENE, robot="panda_salisbury")
    problem = problem_from_scene(scene, preshape="wide", lift=False)
    x = _top_grasp(scene, problem, "wide")
    outcome = problem.evaluator.close_and_score(x)
    assert outcome.force_closure and outcome.n_contacts >= 3 and outcome.score > 0
    forces = outcome.forces
    assert forces.within_limits and 0.0 < outcome.scores["effort_margin"] < 1.0
    assert outcome.scores["effort_margin"] == pytest.approx(forces.effort_margin)
    # the efforts hold the load: e_k / limit_k, most loaded actuator, is 1 - margin
    assert np.max(forces.actuator_efforts / forces.effort_limits) == pytest.approx(1.0 - forces.effort_margin)

    heavy = dataclasses.replace(scene, target=dataclasses.replace(scene.target, mass=20.0))
    heavy_problem = problem_from_scene(heavy, preshape="wide", lift=False)
    rejected = heavy_problem.evaluator.close_and_score(x)
    assert rejected.n_contacts == outcome.n_contacts  # the same closing
    assert not rejected.force_closure and rejected.score == 0.0
    # why: the forces needed (computed as the evaluator does) exceed an actuator's limit
    closing = heavy_problem.evaluator.close(heavy_problem.model.palm_pose(x), x[heavy_problem.model.n_arm:])
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=heavy.target.friction) for c in closing.contacts]
    needed = heavy_problem.evaluator.finger_forces(closing.contacts, grasp_contacts, closing.u,
                                                   heavy_problem.model.palm_pose(x))
    assert not needed.within_limits and (not needed.feasible or needed.effort_margin < 0.0)


def test_planned_forces_keep_the_friction_margin_when_the_fingers_can_apply_them():
    """The Salisbury hand on the box from above, holding its weight (the gravity load case): the
    least-squeeze forces lean on friction to the cones' edges; with the default margin (0.3) every contact stays within 0.7 mu; a box heavy
    enough that the fingers cannot apply the forces with the margin is judged by those at the
    cones' edges (the same as with no margin), which the fingers can apply."""
    import dataclasses

    from graspplan.planning.scene_problem import HandGraspEvaluator

    scene = graspplan.load_scene(BOX_SCENE, robot="panda_salisbury")
    mu = scene.target.friction
    problem = problem_from_scene(scene, preshape="wide", lift=False)
    x = _top_grasp(scene, problem, "wide")

    def forces_of(mass, margin):
        heavy = dataclasses.replace(scene, target=dataclasses.replace(scene.target, mass=mass))
        evaluator = HandGraspEvaluator(heavy, problem.model, friction_margin=margin, synergy=problem.evaluator.synergy,
                                       load_directions="gravity")
        return evaluator.close_and_score(x).forces

    def peak_ratio(forces):
        f, n = forces.contact_forces, forces.normals
        normal = np.sum(f * n, axis=1)
        return float(np.max(np.linalg.norm(f - normal[:, None] * n, axis=1) / normal))

    mass = scene.target.mass
    edge, inside = forces_of(mass, 0.0), forces_of(mass, 0.3)
    assert edge.within_limits and inside.within_limits
    assert peak_ratio(edge) >= mu * np.cos(np.pi / 8) - 1e-6
    assert peak_ratio(inside) <= 0.7 * mu + 1e-6
    # the efforts grow with the load (the weight dominates the 1 N squeeze): between the masses at
    # which each solution reaches the limits, only the one at the cones' edges is within them
    peak = {name: float(np.max(f.actuator_efforts / f.effort_limits)) for name, f in (("edge", edge), ("in", inside))}
    fell_back = False
    for scale in np.geomspace(1.0 / peak["in"], 1.0 / peak["edge"], 6)[1:-1]:
        at_margin = forces_of(mass * scale, 0.3)
        if peak_ratio(at_margin) > 0.7 * mu + 1e-6:  # the margin's forces were beyond the fingers
            fell_back = True
            at_edge = forces_of(mass * scale, 0.0)
            assert at_margin.within_limits
            np.testing.assert_allclose(at_margin.contact_forces, at_edge.contact_forces, atol=1e-9)
    assert fell_back


def test_the_default_load_cases_are_the_six_directions_when_the_fingers_can_hold_them():
    """The Salisbury hand on the box from above: by default ("six_or_gravity") the efforts are
    those of holding the weight along all six directions while the fingers can; a box heavy
    enough that they cannot hold it along all six but can hold its weight gets the weight's
    forces. Either way the reported forces hold the weight straight down (times the load factor),
    which the six-direction efforts balance exactly."""
    import dataclasses

    from graspplan.planning.scene_problem import HandGraspEvaluator

    scene = graspplan.load_scene(BOX_SCENE, robot="panda_salisbury")
    problem = problem_from_scene(scene, preshape="wide", lift=False)
    x = _top_grasp(scene, problem, "wide")

    T_world_palm = problem.model.palm_pose(x)
    closing = problem.evaluator.close(T_world_palm, x[problem.model.n_arm:])
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=scene.target.friction) for c in closing.contacts]

    def forces_of(mass, loads):
        heavy = dataclasses.replace(scene, target=dataclasses.replace(scene.target, mass=mass))
        options = {} if loads is None else {"load_directions": loads}
        evaluator = HandGraspEvaluator(heavy, problem.model, synergy=problem.evaluator.synergy, **options)
        return evaluator.finger_forces(closing.contacts, grasp_contacts, closing.u, T_world_palm)

    mass = scene.target.mass
    default, six, gravity = (forces_of(mass, loads) for loads in (None, "six", "gravity"))
    assert six.within_limits and gravity.within_limits
    np.testing.assert_allclose(default.actuator_efforts, six.actuator_efforts, atol=1e-9)
    com = scene.target.T_world_obj[:3, :3] @ scene.target.center_of_mass + scene.target.T_world_obj[:3, 3]
    lift = np.array([0.0, 0.0, 2.0 * 9.81 * mass])  # HandGraspEvaluator's default load factor 2
    for forces in (six, gravity):  # the equilibrium, from the contact forces alone
        np.testing.assert_allclose(forces.contact_forces.sum(axis=0), lift, atol=1e-6)
        np.testing.assert_allclose(np.cross(forces.positions - com, forces.contact_forces).sum(axis=0), 0.0,
                                   atol=1e-6)
    assert np.max(np.abs(six.actuator_efforts - gravity.actuator_efforts)) > 1e-3  # the other five cases count
    # the lightest of a geometric series of heavier boxes the fingers cannot hold along all six
    heavier = next(mass * scale for scale in np.geomspace(1.0, 100.0, 41)[1:]
                   if not forces_of(mass * scale, "six").within_limits)
    assert forces_of(heavier, "gravity").within_limits
    np.testing.assert_allclose(forces_of(heavier, None).actuator_efforts,
                               forces_of(heavier, "gravity").actuator_efforts, atol=1e-9)


def test_the_plans_grasp_carries_its_forces_and_the_close_segment_is_the_closing_motion(scene, problem):
    """Grasp-RRT on the tabletop: plan.json's grasp has the contact forces, joint torques and
    actuator efforts the evaluator found; the close segment runs through the closing's stops."""
    from graspplan.planning.grasp_rrt import GraspRRTParams, plan_grasp_rrt
    from graspplan.planning.result import GraspChoice

    result = plan_grasp_rrt(problem, time_limit=10.0, seed=0, params=GraspRRTParams(p_grasp=0.3, lift_height=0.0))
    assert result.status is PlanStatus.SOLVED, result.message
    grasp = result.grasp
    hand = scene.hand
    k = grasp.n_contacts
    assert grasp.contact_points.shape == grasp.contact_normals.shape == grasp.contact_forces.shape == (k, 3)
    assert grasp.joint_torques.shape == (len(hand.joint_names),)
    assert grasp.actuator_efforts.shape == (hand.n_actuated,)
    # the efforts hold every load case, the weight straight down (whose torques are reported) among them
    down = np.abs(hand.coupling.T @ grasp.joint_torques) / np.sum(hand.coupling**2, axis=0)
    assert np.all(grasp.actuator_efforts >= down - 1e-12) and np.max(grasp.actuator_efforts) > 0.0
    assert np.all(grasp.actuator_efforts <= problem.evaluator.effort_limits)
    # the forces hold the object against load_factor times its weight (straight down, the first case)
    weight = problem.evaluator.load_factor * 9.81 * scene.target.mass
    np.testing.assert_allclose(grasp.contact_forces.sum(axis=0), [0.0, 0.0, weight], atol=1e-6)
    again = GraspChoice.from_dict(grasp.to_dict())
    np.testing.assert_array_equal(again.actuator_efforts, grasp.actuator_efforts)
    np.testing.assert_array_equal(again.contact_forces, grasp.contact_forces)
    close = result.segment("close").waypoints
    np.testing.assert_array_equal(close[0], grasp.q_grasp)
    np.testing.assert_array_equal(close[-1], grasp.q_closed)
    # the arm stands still while the fingers close
    np.testing.assert_array_equal(close[:, scene.robot.arm_indices], np.tile(grasp.q_grasp[scene.robot.arm_indices],
                                                                             (len(close), 1)))
