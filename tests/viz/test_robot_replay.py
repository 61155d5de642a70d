from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from graspplan.errors import InputError
from graspplan.timing import Segment, Trajectory
from graspplan.viz import GraspReplay, frame_visuals, grasp_time, robot_pose_scene, robot_replay_scene


class SlideTurnRobot:
    """A stand-in robot: a fixed base and a palm that slides along x by q[0] [m] and turns about
    z by q[1] [rad]; one visual per link. Its tcp is the palm frame turned to approach downward
    (tcp z = world -z)."""

    name = "toy"
    n_dof = 2
    link_names = ("base", "palm")
    hand = SimpleNamespace(palm_link="palm", link_names=())

    def __init__(self):
        self.visual_shapes = (
            SimpleNamespace(link="base", link_index=0, mesh=trimesh.creation.box((0.2, 0.2, 0.1)),
                            T_link_visual=np.eye(4), rgba=np.array([0.5, 0.5, 0.5, 1.0])),
            SimpleNamespace(link="palm", link_index=1, mesh=trimesh.creation.box((0.05, 0.1, 0.02)),
                            T_link_visual=trimesh.transformations.translation_matrix([0.0, 0.0, 0.01]),
                            rgba=np.array([0.2, 0.2, 0.8, 1.0])),
        )

    def link_index(self, link):
        return self.link_names.index(link)

    def tool_pose(self, q):
        return self.link_transforms_batch(q)[0, 1] @ trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0])

    def link_transforms_batch(self, Q):
        Q = np.atleast_2d(Q)
        T = np.tile(np.eye(4), (len(Q), 2, 1, 1))
        for k, (x, angle) in enumerate(Q):
            T[k, 1] = trimesh.transformations.rotation_matrix(angle, [0, 0, 1])
            T[k, 1, :3, 3] = [x, 0.0, 0.3]
        return T


def trajectory():
    """Slide 0.4 m in 1 s (transit), rest 0.5 s (close), then turn a quarter turn in 1 s (lift)."""
    t = np.linspace(0.0, 2.5, 26)
    x = np.interp(t, [0.0, 1.0, 2.5], [0.0, 0.4, 0.4])
    angle = np.interp(t, [0.0, 1.5, 2.5], [0.0, 0.0, np.pi / 2])
    q = np.stack([x, angle], axis=1)
    return Trajectory(t=t, q=q, qd=np.gradient(q, t, axis=0), qdd=np.zeros_like(q),
                      segments=(Segment("transit", 0, 10), Segment("close", 10, 15), Segment("lift", 15, 25)))


def scene_objects():
    T_world_target = trimesh.transformations.translation_matrix([0.4, 0.0, 0.25])
    return (SimpleNamespace(name="table", mesh=trimesh.creation.box((1.0, 1.0, 0.02)), T_world_obj=np.eye(4)),
            SimpleNamespace(name="target", mesh=trimesh.creation.box((0.04, 0.04, 0.08)), T_world_obj=T_world_target))


def grasp():
    # Two fingers pinching the target at its sides (x = 0.4 -/+ 0.02 m), pushing inward.
    return GraspReplay("target", grasp_time(trajectory()), [[0.38, 0.0, 0.25], [0.42, 0.0, 0.25]],
                       [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], mu=0.5)


def bodies(scene):
    return {b.name: b for b in scene.bodies}


def test_grasp_time_is_the_end_of_the_closing_segment():
    assert grasp_time(trajectory()) == pytest.approx(1.5)


def test_links_follow_forward_kinematics_at_every_frame():
    robot, traj = SlideTurnRobot(), trajectory()
    scene = robot_replay_scene(robot, traj, scene_objects(), grasp())
    times = scene.frame_times()
    palm = bodies(scene)["toy.palm"]
    expected = robot.link_transforms_batch(traj.sample(times)[0])[:, 1]
    np.testing.assert_allclose(palm.track.sample(times), expected, atol=1e-12)
    # The visual is placed in the link frame by T_link_visual.
    np.testing.assert_allclose(palm.visuals[0].mesh.bounds, [[-0.025, -0.05, 0.0], [0.025, 0.05, 0.02]], atol=1e-12)
    assert bodies(scene)["toy.base"].track.is_fixed is False  # sampled along, though it does not move


def test_the_target_stays_until_the_grasp_then_moves_with_the_palm():
    robot, traj = SlideTurnRobot(), trajectory()
    objects = scene_objects()
    scene = robot_replay_scene(robot, traj, objects, grasp())
    target = bodies(scene)["target"]
    before = np.linspace(0.0, 1.5, 7)
    np.testing.assert_allclose(target.track.sample(before), [objects[1].T_world_obj] * 7, atol=1e-12)
    # After a quarter turn of the palm about its z axis through (0.4, 0, 0.3), the target below the
    # palm axis (offset (0, 0, -0.05)) stays put in position and turns by a quarter turn.
    T_end = target.track.sample([2.5])[0]
    expected = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    expected[:3, 3] = [0.4, 0.0, 0.25]
    np.testing.assert_allclose(T_end, expected, atol=1e-9)
    # And in between it is rigidly attached: T_palm_target is constant.
    times = np.linspace(1.5, 2.5, 11)
    T_palm = bodies(scene)["toy.palm"].track.sample(times)
    T_palm_target = np.linalg.inv(T_palm) @ target.track.sample(times)
    np.testing.assert_allclose(T_palm_target, [T_palm_target[0]] * len(times), atol=1e-9)
    assert bodies(scene)["table"].track.is_fixed


def test_contacts_sit_on_the_target_from_the_grasp_on():
    scene = robot_replay_scene(SlideTurnRobot(), trajectory(), scene_objects(), grasp())
    contacts, target = bodies(scene)["contacts"], bodies(scene)["target"]
    assert contacts.visible_from == pytest.approx(1.5)
    assert contacts.track is target.track
    # Visuals come as (point sphere, cone) per contact; the sphere centres are the contact points
    # in the target frame: (-/+0.02, 0, 0).
    centres = [v.mesh.bounds.mean(axis=0) for v in contacts.visuals[::2]]
    np.testing.assert_allclose(centres, [[-0.02, 0.0, 0.0], [0.02, 0.0, 0.0]], atol=1e-12)
    # The first cone opens outward (-x from the left contact), half-angle atan(0.5).
    cone = contacts.visuals[1].mesh
    assert cone.bounds[0][0] == pytest.approx(-0.02 - 0.03)
    assert cone.extents[1] == pytest.approx(2 * 0.5 * 0.03, rel=1e-3)


def test_a_motion_only_replay_has_no_contacts_and_still_objects():
    scene = robot_replay_scene(SlideTurnRobot(), trajectory(), scene_objects())
    assert "contacts" not in bodies(scene)
    assert bodies(scene)["target"].track.is_fixed


def test_bad_input_names_the_field():
    robot, traj = SlideTurnRobot(), trajectory()
    with pytest.raises(InputError, match="grasp.object_name: no object 'mug'. Available objects: table, target"):
        robot_replay_scene(robot, traj, scene_objects(), GraspReplay("mug", 1.0, [], [], 0.5))
    with pytest.raises(InputError, match="grasp.t_grasp"):
        robot_replay_scene(robot, traj, scene_objects(), GraspReplay("target", 9.0, [], [], 0.5))
    robot.n_dof = 3
    with pytest.raises(InputError, match="trajectory.q"):
        robot_replay_scene(robot, traj, scene_objects())


def test_a_single_configuration_gives_a_still_replay():
    robot = SlideTurnRobot()
    at_rest = Trajectory.at_rest(np.array([0.4, 0.0]), "close")
    scene = robot_replay_scene(robot, at_rest, scene_objects(), GraspReplay("target", 0.0, [[0.38, 0, 0.25]],
                                                                           [[1.0, 0, 0]], mu=0.3))
    assert all(b.track.is_fixed for b in scene.bodies)
    assert scene.duration == 0.0 and not scene.is_animated
    np.testing.assert_allclose(bodies(scene)["toy.palm"].track.T_world_body[0],
                               robot.link_transforms_batch([[0.4, 0.0]])[0, 1])


def test_frame_axes_point_along_x_y_z():
    for axis, visual in enumerate(frame_visuals(length=0.1, radius=0.002)):
        lo, hi = visual.mesh.bounds
        assert lo[axis] == pytest.approx(0.0, abs=1e-12) and hi[axis] == pytest.approx(0.1)
        others = [k for k in range(3) if k != axis]
        assert np.all(np.abs(visual.mesh.vertices[:, others]) <= 0.002 + 1e-12)
        assert visual.rgba[axis] > 0.5 and np.all(visual.rgba[others] < 0.5)  # x red, y green, z blue


def test_robot_pose_scene_draws_the_links_and_tool_frames_where_fk_puts_them():
    from graspplan.robot import load_robot

    robot = load_robot("panda_gripper")
    q = robot.q_home
    scene = robot_pose_scene(robot, q)
    bodies = {b.name: b for b in scene.bodies}
    assert not scene.is_animated
    for frame in robot.tool_frames:
        np.testing.assert_allclose(bodies[f"frame.{frame}"].track.T_world_body[0], robot.tool_pose(q, frame))
    hand = bodies["panda_gripper.panda_hand"]
    np.testing.assert_allclose(hand.track.T_world_body[0], robot.link_transforms(q)[robot.link_index("panda_hand")])
    assert len(bodies) == len({s.link for s in robot.visual_shapes}) + len(robot.tool_frames)


def tall_wall(y: float):
    """A 0.6 m tall wall along x beside the target (at y = 0), on the side ``y`` [m]."""
    return SimpleNamespace(name="wall", mesh=trimesh.creation.box((0.8, 0.02, 0.6)),
                           T_world_obj=trimesh.transformations.translation_matrix([0.4, y, 0.3]))


def test_the_default_camera_looks_at_the_grasp_from_the_approach_side_past_what_hides_it():
    from graspplan.viz.replay import visible_fraction
    from graspplan.viz.robot_replay import APPROACH_VIEW_CONES_DEG, approach_views

    robot, traj = SlideTurnRobot(), trajectory()
    directions, _ = approach_views(robot.tool_pose(traj.sample(1.5)[0])[:3, 2])
    for wall_y in (None, 0.06, -0.06):
        objects = scene_objects() + (() if wall_y is None else (tall_wall(wall_y),))
        scene = robot_replay_scene(robot, traj, objects, grasp())
        camera = scene.camera
        view = (camera.position - camera.target) / np.linalg.norm(camera.position - camera.target)
        # the palm came down onto the target: the camera is above it, within the cones tried
        assert np.degrees(np.arccos(view[2])) <= max(APPROACH_VIEW_CONES_DEG) + 1e-9
        if wall_y is not None:
            assert np.sign(view[1]) == -np.sign(wall_y)  # on the side the wall leaves open
        seen = visible_fraction(scene, "target", 1.5, np.vstack([directions, view]))
        assert seen[-1] >= 0.9 * seen[:-1].max() and seen[-1] > 0.0
    # it looks at the middle of the palm and the target at the grasp
    palm = bodies(scene)["toy.palm"].track.sample([1.5])[0]
    lo = np.minimum(palm[:3, 3] + [-0.025, -0.05, 0.0], [0.38, -0.02, 0.21])
    hi = np.maximum(palm[:3, 3] + [0.025, 0.05, 0.02], [0.42, 0.02, 0.29])
    np.testing.assert_allclose(camera.target, 0.5 * (lo + hi), atol=1e-9)


def test_approach_views_ring_the_reversed_approach_axis():
    from graspplan.viz.robot_replay import APPROACH_VIEW_CONES_DEG, approach_views

    axis = np.array([1.0, 0.0, -0.2]) / np.linalg.norm([1.0, 0.0, -0.2])  # into a shelf, slightly down
    directions, angles = approach_views(axis)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=1), 1.0)
    np.testing.assert_allclose(np.degrees(np.arccos(directions @ -axis)), angles, atol=1e-9)
    assert set(angles) == {0.0, *APPROACH_VIEW_CONES_DEG}
    # straight down: the reversed axis (vertical) is left out, the cones are kept
    directions, angles = approach_views(np.array([0.0, 0.0, -1.0]))
    assert 0.0 not in angles and np.all(directions[:, 2] > 0.0)
