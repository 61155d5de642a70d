"""The verdict cannot be fooled: hand-made edits of a real plan (the shipped tabletop plan of the
three-finger hand, seed 0) are judged not held, each for its own reason; a grasp that only holds
against -z is caught by gravity along its approach axis; a strong, well-centred power grasp is
held by every test."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh

from graspplan.scene import load_scene
from graspplan.scene.geometry import penetration_depth
from graspplan.scene.objects import Primitive
from graspplan.sim import ValidationParams, validate_grasp
from graspplan.timing import Segment, Trajectory

from .conftest import BOX_SCENE, grasp_trajectory

REPO = Path(__file__).resolve().parents[2]
CYLINDER_SCENE = Path(__file__).with_name("cylinder_on_table.yaml")


@pytest.fixture(scope="module")
def real_plan():
    """(scene, timed trajectory) of configs/tabletop_barrett.yaml, seed 0, planned without Grasp-RRT's
    grasp prior: the hand-made edits below are built for that plan's side approach of the mug."""
    from graspplan.experiment.config import load_config
    from graspplan.experiment.pipeline import prepare, run_planner

    config = load_config(REPO / "configs" / "tabletop_barrett.yaml")
    rrt = config.planner.grasp_rrt.model_copy(update={"p_prior": 0.0})
    prepared = prepare(config.model_copy(update={"planner": config.planner.model_copy(update={"grasp_rrt": rrt})}))
    result = run_planner(prepared, seed=0)
    assert result.solved, result.message
    return prepared.scene, result.trajectory


def retimed(trajectory: Trajectory, q: np.ndarray) -> Trajectory:
    """The trajectory's times and segments with new positions q (velocities by finite differences)."""
    qd = np.gradient(q, trajectory.t, axis=0)
    return Trajectory(t=trajectory.t, q=q, qd=qd, qdd=np.gradient(qd, trajectory.t, axis=0),
                      segments=trajectory.segments)


def test_the_real_plan_itself_is_held(real_plan):
    scene, trajectory = real_plan
    verdict = validate_grasp(scene, trajectory)
    assert verdict.success, verdict.reason


def test_fingers_that_never_close_hold_nothing(real_plan):
    # the hand stays in its pre-shape through "close" and "lift"
    scene, trajectory = real_plan
    hand_joints = scene.robot.hand_indices
    close = trajectory.segment("close")
    q = trajectory.q.copy()
    q[close.start :, hand_joints] = q[close.start, hand_joints]
    verdict = validate_grasp(scene, retimed(trajectory, q))
    assert not verdict.success
    assert verdict.reason.startswith("lift_hold: the object moved")
    assert verdict.test("lift_hold").worst_slip_m > 0.05  # left on the table as the palm rose 10 cm


@pytest.mark.parametrize("way, reason", [("back", "lift_hold: "), ("sideways", "pushed before closing: ")])
def test_a_hand_3_cm_off_the_grasp_is_not_held(real_plan, way, reason):
    """The whole motion from the approach on shifted 3 cm (back along the approach axis, or sideways),
    through the arm's inverse kinematics."""
    scene, trajectory = real_plan
    robot = scene.robot
    approach, close = trajectory.segment("approach"), trajectory.segment("close")
    axis = robot.tool_pose(trajectory.q[close.end])[:3, 2]
    side = np.cross(axis, [0.0, 0.0, 1.0])
    offset = -0.03 * axis if way == "back" else 0.03 * side / np.linalg.norm(side)
    q = trajectory.q.copy()
    rng = np.random.default_rng(0)
    t0 = trajectory.t[approach.start]
    for i in range(approach.start, len(trajectory.t)):
        T = robot.tool_pose(trajectory.q[i])
        T[:3, 3] += offset * min(1.0, (trajectory.t[i] - t0) / 0.3)  # eased in over the first 0.3 s
        q[i] = robot.ik(T, rng=rng, q_seed=q[i - 1], q_hand=trajectory.q[i, robot.hand_indices], restarts=0)
    verdict = validate_grasp(scene, retimed(trajectory, q))
    assert not verdict.success
    assert verdict.reason.startswith(reason), verdict.reason


def test_a_start_with_a_fingertip_5_mm_inside_the_object_is_a_penetration(real_plan):
    """The plan's closed grasp with finger 3 flexed further until its distal link's vertices reach
    5 mm into the mug (trimesh's signed distance: a lower bound of the depth), made the start."""
    scene, trajectory = real_plan
    robot, hand = scene.robot, scene.robot.hand
    close = trajectory.segment("close")
    q_closed = trajectory.q[close.end]
    u_closed = hand.contract(q_closed[robot.hand_indices])
    link = "bh_f3_dist"
    shapes = [s for s in robot.collision_shapes if s.link == link]
    T_obj_world = np.linalg.inv(scene.target.T_world_obj)

    def inside(du: float) -> tuple[float, np.ndarray]:
        u = u_closed + du * np.eye(hand.n_actuated)[3]
        q = q_closed.copy()
        q[robot.hand_indices] = hand.expand(u)
        T_world_link = robot.link_transforms(q)[robot.link_index(link)]
        depth = max(float(trimesh.proximity.signed_distance(
            scene.target.mesh, trimesh.transform_points(s.mesh.vertices, T_obj_world @ T_world_link @ s.T_link_shape)
        ).max()) for s in shapes)
        return depth, q

    lo, hi = 0.0, 0.5
    for _ in range(30):
        lo, hi = (lo, (lo + hi) / 2) if inside((lo + hi) / 2)[0] >= 0.005 else ((lo + hi) / 2, hi)
    depth, q_in = inside(hi)
    assert depth == pytest.approx(0.005, abs=1e-4)
    # the plan from there: stay closed, then the planned lift, with finger 3 kept in
    k = close.start
    q = trajectory.q[k:].copy()
    q[:, robot.hand_indices] = q_in[robot.hand_indices]
    t = trajectory.t[k:] - trajectory.t[k]
    segments = (Segment("close", 0, close.end - k), Segment("lift", close.end - k, len(t) - 1))
    plan = retimed(Trajectory(t=t, q=q, qd=np.zeros_like(q), qdd=np.zeros_like(q), segments=segments), q)
    verdict = validate_grasp(dataclasses.replace(scene, q_start=q[0]), plan)
    assert not verdict.success
    assert verdict.reason.startswith("penetration before anything moves: robot:bh_f3_dist / target overlap by")
    # pybullet's depth (a convex hull, and a collision margin of up to 1 mm) is at least trimesh's bound
    assert 0.005 <= verdict.penetration_m <= 0.008
    assert verdict.tests == ()


def test_an_object_shoved_before_closing_is_not_held(real_plan):
    """The mug 1.5 cm closer to where the hand comes from (horizontally): the approach shoves it."""
    scene, trajectory = real_plan
    axis = scene.robot.tool_pose(trajectory.q[trajectory.segment("close").end])[:3, 2]
    towards_hand = -np.array([axis[0], axis[1], 0.0]) / np.linalg.norm(axis[:2])
    T_world_obj = np.array(scene.target.T_world_obj, dtype=float)
    T_world_obj[:3, 3] += 0.015 * towards_hand
    target = dataclasses.replace(scene.target, T_world_obj=T_world_obj)
    assert all(penetration_depth(target, obstacle) == 0.0 for obstacle in scene.obstacles)  # a valid scene
    verdict = validate_grasp(dataclasses.replace(scene, target=target), trajectory)
    assert not verdict.success
    assert verdict.reason.startswith("pushed before closing: ")
    assert verdict.push_m > 0.005 or verdict.push_deg > 5.0


def plate_scene(friction: float):
    """A 7 x 16 x 2 cm plate resting on two pedestals 13 cm apart (table top z = 0, plate top at
    12 cm), for the Panda gripper: the lower jaw fits under the plate between the pedestals."""
    scene = load_scene(BOX_SCENE)
    table = scene.obstacles[0]

    def box(name, extents, xyz, template):
        T = np.eye(4)
        T[:3, 3] = xyz
        return dataclasses.replace(template, name=name, mesh=trimesh.creation.box(extents=extents),
                                   primitive=Primitive("box", extents), T_world_obj=T)

    plate = dataclasses.replace(box("plate", (0.07, 0.16, 0.02), [0.5, 0.0, 0.11], scene.target), mass=0.2,
                                friction=friction, torsional_friction=0.0, center_of_mass=np.zeros(3))
    pedestals = tuple(box(f"pedestal_{i}", (0.07, 0.03, 0.10), [0.5, y, 0.05], table)
                      for i, y in enumerate((0.065, -0.065)))
    return dataclasses.replace(scene, target=plate, obstacles=(table, *pedestals))


@pytest.mark.parametrize("friction, held", [(0.02, False), (0.8, True)])
def test_a_grasp_that_only_holds_against_minus_z_drops_along_its_approach(friction, held):
    """The jaws close vertically on the plate from the side (approach +x): against -z the lower
    jaw carries it, along the approach only friction does. With mu = 0.02 friction gives
    2 mu F = 0.8 N < m g = 2 N: lift_hold and -z hold, +x drops it; with mu = 0.8 all hold."""
    scene = plate_scene(friction)
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]  # approach +x, jaws along z
    T_world_grasp[:3, 3] = [0.5, 0.0, 0.11]
    trajectory = grasp_trajectory(scene, T_world_grasp, u_closed=np.array([0.0]))
    verdict = validate_grasp(dataclasses.replace(scene, q_start=trajectory.q[0]), trajectory)
    assert verdict.test("lift_hold").held, verdict.test("lift_hold").reason
    gravity = verdict.test("gravity_6dir")
    assert verdict.success is held and gravity.held is held, verdict.reason
    if not held:
        assert verdict.reason.startswith("gravity_6dir: ")
        assert "+x" in gravity.failed_parts  # along the approach axis
        assert "-z" not in gravity.failed_parts and "+z" not in gravity.failed_parts


@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_a_strong_well_centred_power_grasp_is_held_by_every_test(engine):
    """The three fingers wrap a 5 cm cylinder from the side, the palm 2 mm from it: the palm pose
    follows from the hand's geometry (knuckles 8.8 cm above the palm frame, cylinder axis one
    radius further), the closing from the hand's own close-until-contact. Both engines judge it
    held by every test."""
    scene = load_scene(CYLINDER_SCENE)
    hand = scene.robot.hand
    radius = scene.target.primitive.params[0]
    R_world_palm = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # approach +x, fingers close along y
    T_world_palm = np.eye(4)
    T_world_palm[:3, :3] = R_world_palm
    centre = np.asarray(scene.target.T_world_obj)[:3, 3] + [0.0, 0.0, 0.03]
    T_world_palm[:3, 3] = centre - (0.088 + radius + 0.002) * R_world_palm[:, 2]
    closing = hand.close_until_contact(T_world_palm, hand.preshapes["open"], scene.target.mesh,
                                       np.asarray(scene.target.T_world_obj))
    assert all(closing.finger_stopped_by_contact)
    trajectory = grasp_trajectory(scene, T_world_palm @ hand.T_palm_tcp, u_closed=closing.u, via_height_m=0.15,
                                  speed=0.5)
    verdict = validate_grasp(dataclasses.replace(scene, q_start=trajectory.q[0]), trajectory,
                             params=ValidationParams(engine=engine))
    assert verdict.success, verdict.reason
    assert [t.name for t in verdict.tests] == ["lift_hold", "gravity_6dir", "shake", "transport"]
    for test in verdict.tests:
        assert test.ran and test.held, (test.name, test.reason)
        assert test.worst_slip_m < 0.005 and test.worst_rotation_deg < 5.0, test


def test_a_mesh_target_sunk_into_its_table_is_a_start_penetration_that_names_the_collision_margin(real_plan):
    """The mug 0.3 mm into the table (the scene loader lets a target start up to 1 mm inside): pybullet
    reads it 1.3 mm deep, its 1 mm collision margin on top, and the reason says why."""
    scene, trajectory = real_plan
    T_world_obj = scene.target.T_world_obj.copy()
    T_world_obj[2, 3] -= 0.0013  # the shipped mug stands 1 mm above the table
    sunk = dataclasses.replace(scene.target, T_world_obj=T_world_obj)
    table = next(o for o in scene.obstacles if o.name == "table")
    assert penetration_depth(sunk, table) == pytest.approx(3e-4, abs=5e-5)
    verdict = validate_grasp(dataclasses.replace(scene, target=sunk), trajectory)
    assert not verdict.success and verdict.tests == ()
    assert verdict.reason.startswith("penetration before anything moves: target / obstacle:table overlap by 1.3 mm")
    assert verdict.reason.endswith("so a mesh target must stand 1 mm clear of its support")
