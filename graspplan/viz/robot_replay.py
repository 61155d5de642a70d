"""Build a replay of a plan: the robot's links along the timed trajectory, the scene's objects, and
the grasped object following the palm from the grasp on, with its contacts and friction cones; or a
still page of the robot in one configuration with its tool frames drawn.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from graspplan.errors import InputError
from graspplan.viz.replay import (
    Camera,
    PoseTrack,
    ReplayBody,
    ReplayMarker,
    ReplayScene,
    ReplayVisual,
    body_name,
    body_poses_at,
    check_rgba,
    check_transforms,
    contact_visuals,
    default_camera,
    frame_times,
    framing_camera,
    visible_fraction,
)

log = logging.getLogger(__name__)

TARGET_RGBA = (0.95, 0.6, 0.1, 1.0)
AXIS_RGBA = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0))  # x red, y green, z blue
OBSTACLE_RGBA = (0.55, 0.55, 0.6, 1.0)
CONTACTS_BODY = "contacts"


@dataclass(frozen=True, eq=False)
class GraspReplay:
    """The grasp to show.

    Attributes:
        object_name: name of the grasped scene object.
        t_grasp: time [s] from which the object moves rigidly with the palm and the contacts show.
        p_world: (m, 3) contact points at the grasp, world frame [m].
        n_world: (m, 3) contact normals at the grasp, world frame, unit, pointing into the object.
        mu: Coulomb friction coefficient; the cones have half-angle ``atan(mu)``.
        f_world: (m, 3) the force each finger applies at its contact, world frame [N], drawn as
            arrows; None draws none.
    """

    object_name: str
    t_grasp: float
    p_world: np.ndarray
    n_world: np.ndarray
    mu: float
    f_world: np.ndarray | None = None

    def __post_init__(self):
        p = np.asarray(self.p_world, dtype=float).reshape(-1, 3)
        n = np.asarray(self.n_world, dtype=float).reshape(-1, 3)
        if p.shape != n.shape or not (np.all(np.isfinite(p)) and np.all(np.isfinite(n))):
            raise InputError(f"need finite points and normals of equal count, got {p.shape} and {n.shape}",
                             source="replay", field="grasp.contacts")
        if not np.isfinite(self.t_grasp) or self.t_grasp < 0.0:
            raise InputError(f"t_grasp must be >= 0 s, got {self.t_grasp}", source="replay", field="grasp.t_grasp")
        object.__setattr__(self, "p_world", p)
        object.__setattr__(self, "n_world", n)
        if self.f_world is not None:
            f = np.asarray(self.f_world, dtype=float).reshape(-1, 3)
            if f.shape != p.shape or not np.all(np.isfinite(f)):
                raise InputError(f"need finite forces, one per contact, got {f.shape} for {p.shape[0]} contacts",
                                 source="replay", field="grasp.forces")
            object.__setattr__(self, "f_world", f)

    @classmethod
    def from_hand_contacts(cls, object_name: str, t_grasp: float, contacts: Sequence, mu: float) -> GraspReplay:
        """From :class:`graspplan.robot.HandContact` s (``position``, ``normal`` in world, inward)."""
        return cls(object_name, t_grasp, [c.position for c in contacts], [c.normal for c in contacts], mu)


def grasp_time(trajectory, label: str = "close") -> float:
    """Time [s] at the end of the trajectory's segment ``label``: the fingers have closed there."""
    return float(trajectory.t[trajectory.segment(label).end])


def robot_replay_scene(robot, trajectory, objects: Sequence = (), grasp: GraspReplay | None = None, *,
                       fps: float = 30.0, camera: Camera | None = None, target_rgba=TARGET_RGBA,
                       obstacle_rgba=OBSTACLE_RGBA, markers: Sequence[ReplayMarker] = ()) -> ReplayScene:
    """The replay of a plan.

    Args:
        robot: a :class:`graspplan.robot.RobotModel` (``visual_shapes``, ``link_transforms_batch``).
        trajectory: a :class:`graspplan.timing.Trajectory` over ``robot.joint_names`` (t [s], q).
        objects: scene objects (``name``, ``mesh`` in the object frame [m], ``T_world_obj`` (4, 4)),
            e.g. :class:`graspplan.scene.SceneObject`; they stay put unless grasped.
        grasp: the grasp, or None for a motion-only replay.
        fps: animation frame rate [1/s]; the robot is sampled at these times.
        camera: the initial view; None: the grasp seen from the side the hand approached
            (:func:`grasp_camera`), or without a grasp the robot's motion.
        target_rgba, obstacle_rgba: colours of the grasped object and of the other objects.
        markers: named moments to list on the page (e.g. the physics verdict's tests).
    """
    if trajectory.q.shape[1] != robot.n_dof:
        raise InputError(f"trajectory has {trajectory.q.shape[1]} joints, robot {robot.name!r} has {robot.n_dof}",
                         source="replay", field="trajectory.q")
    objects = tuple(objects)
    names = [o.name for o in objects]
    if grasp is not None:
        if grasp.object_name not in names:
            raise InputError(f"no object {grasp.object_name!r}. Available objects: {', '.join(names) or 'none'}",
                             source="replay", field="grasp.object_name")
        if grasp.t_grasp > trajectory.duration:
            raise InputError(f"t_grasp {grasp.t_grasp} s is after the trajectory's end {trajectory.duration} s",
                             source="replay", field="grasp.t_grasp")
    if not np.isfinite(fps) or fps <= 0.0:
        raise InputError(f"fps must be positive, got {fps}", source="replay", field="fps")
    # The robot is sampled at the animation's frames, and at the grasp so the hand-over is exact.
    times = frame_times(trajectory.duration, fps)
    if grasp is not None:
        times = np.union1d(times, [grasp.t_grasp])
    Ts_world_link = robot.link_transforms_batch(trajectory.sample(times)[0])  # (m, n_links, 4, 4)

    bodies = list(_link_bodies(robot, times, Ts_world_link))
    n_robot_bodies = len(bodies)
    for obj in objects:
        T_world_obj = check_transforms(obj.T_world_obj, f"{obj.name}.T_world_obj")
        grasped = grasp is not None and obj.name == grasp.object_name
        rgba = check_rgba(target_rgba if grasped else obstacle_rgba)
        track = _grasped_track(robot, times, Ts_world_link, grasp, T_world_obj) if grasped else \
            PoseTrack.fixed(T_world_obj)
        bodies.append(ReplayBody(body_name(obj.name), (ReplayVisual.from_mesh(obj.mesh, rgba=rgba),), track))
        if grasped and len(grasp.p_world):
            T_obj_world = np.linalg.inv(T_world_obj)
            p_obj = grasp.p_world @ T_obj_world[:3, :3].T + T_obj_world[:3, 3]
            n_obj = grasp.n_world @ T_obj_world[:3, :3].T
            f_obj = None if grasp.f_world is None else grasp.f_world @ T_obj_world[:3, :3].T
            bodies.append(ReplayBody(CONTACTS_BODY, contact_visuals(p_obj, n_obj, grasp.mu, f_body=f_obj), track,
                                     visible_from=grasp.t_grasp))
    scene = ReplayScene(tuple(bodies), fps=fps, camera=camera, markers=tuple(markers))
    if camera is not None:
        return scene
    if grasp is None:  # frame what moves (the robot), not the whole table and its walls
        return dataclasses.replace(scene, camera=default_camera(ReplayScene(tuple(bodies[:n_robot_bodies]), fps=fps)))
    T_world_tcp = robot.tool_pose(trajectory.sample(grasp.t_grasp)[0])
    return dataclasses.replace(scene, camera=grasp_camera(scene, robot, grasp, T_world_tcp[:3, 2]))


APPROACH_VIEW_CONES_DEG = (20.0, 40.0, 60.0)
"""Angles [deg] off the reversed approach axis at which :func:`grasp_camera` tries views."""
APPROACH_VIEW_AZIMUTHS = 12
"""Views tried on each cone, evenly around it."""
NEARLY_AS_VISIBLE = 0.9
"""Views seeing at least this share of the best view's visible surface count as good as it."""


def approach_views(approach_axis) -> tuple[np.ndarray, np.ndarray]:
    """Candidate view directions (k, 3), from the object towards the camera, on cones around the
    reversed approach axis (3,; the direction the hand moved in), with each one's angle off that
    axis [deg] (k,); directions within 85 degrees of the vertical are left out (the viewer's up is z)."""
    back = -np.asarray(approach_axis, dtype=float)
    back /= np.linalg.norm(back)
    helper = np.array([0.0, 0.0, 1.0]) if abs(back[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(back, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(back, e1)
    azimuths = 2.0 * np.pi * np.arange(APPROACH_VIEW_AZIMUTHS) / APPROACH_VIEW_AZIMUTHS
    directions, angles = [back], [0.0]
    for cone in APPROACH_VIEW_CONES_DEG:
        a = np.radians(cone)
        for phi in azimuths:
            directions.append(np.cos(a) * back + np.sin(a) * (np.cos(phi) * e1 + np.sin(phi) * e2))
            angles.append(cone)
    directions, angles = np.array(directions), np.array(angles)
    keep = np.abs(directions[:, 2]) < np.cos(np.radians(5.0))
    return directions[keep], angles[keep]


def grasp_camera(scene: ReplayScene, robot, grasp: GraspReplay, approach_axis) -> Camera:
    """The default view of a grasp: from the side the hand approached, looking at the hand and the
    object, with the robot in view.

    Of the views on cones around the reversed approach axis (:func:`approach_views`), the ones that
    see nearly the most of the object at the grasp (:func:`~graspplan.viz.replay.visible_fraction`,
    everything else in the scene hiding it) are kept, then the one nearest the axis, then the
    highest. The camera looks at the middle of the hand and the object, as close as it can be with
    the whole robot in view at the grasp.

    Args:
        approach_axis: (3,) the direction the hand approached in (the tcp's z axis at the grasp).
    """
    t = grasp.t_grasp
    poses = body_poses_at(scene, t)
    by_name = {b.name: b for b in scene.bodies}
    prefix = f"{body_name(robot.name)}."
    hand = {body_name(f"{robot.name}.{link}") for link in (robot.hand.palm_link, *robot.hand.link_names)}
    target = body_name(grasp.object_name)

    def corners(names) -> np.ndarray:
        boxes = [trimesh.bounds.corners(v.mesh.bounds) @ poses[n][:3, :3].T + poses[n][:3, 3]
                 for n in names if n in poses for v in by_name[n].visuals]
        return np.concatenate(boxes)

    directions, angles = approach_views(approach_axis)
    seen = visible_fraction(scene, target, t, directions)
    good = seen >= NEARLY_AS_VISIBLE * seen.max()
    best = min(np.flatnonzero(good), key=lambda k: (angles[k], -directions[k, 2]))
    log.debug("replay camera: %.0f deg off the approach axis, %.0f%% of the object's surface visible",
              angles[best], 100 * seen[best])
    focus = corners(hand | {target})
    look_at = 0.5 * (focus.min(axis=0) + focus.max(axis=0))
    robot_bodies = [name for name in poses if name.startswith(prefix)]
    return framing_camera(look_at, directions[best], np.vstack([focus, corners(robot_bodies)]))


def _link_bodies(robot, times: np.ndarray, Ts_world_link: np.ndarray):
    """One body per link that has visuals, tracking its FK at ``times``."""
    by_link: dict[int, list] = {}
    for shape in robot.visual_shapes:
        by_link.setdefault(shape.link_index, []).append(shape)
    for link_index, shapes in by_link.items():
        # VisualShape.mesh is already scaled: only its placement in the link remains to apply.
        visuals = tuple(ReplayVisual.from_mesh(s.mesh, rgba=s.rgba, T_body_mesh=s.T_link_visual) for s in shapes)
        track = PoseTrack(times, Ts_world_link[:, link_index]) if len(times) > 1 else \
            PoseTrack.fixed(Ts_world_link[0, link_index])
        yield ReplayBody(body_name(f"{robot.name}.{robot.link_names[link_index]}"), visuals, track)


def _grasped_track(robot, times, Ts_world_link, grasp: GraspReplay, T_world_obj) -> PoseTrack:
    """Still at ``T_world_obj`` until ``t_grasp``, then rigidly attached to the palm."""
    if len(times) == 1:
        return PoseTrack.fixed(T_world_obj)
    Ts_world_palm = Ts_world_link[:, robot.link_index(robot.hand.palm_link)]
    i_grasp = int(np.searchsorted(times, grasp.t_grasp))  # times holds t_grasp exactly
    T_palm_obj = np.linalg.inv(Ts_world_palm[i_grasp]) @ T_world_obj
    T = np.where((times <= grasp.t_grasp)[:, None, None], T_world_obj, Ts_world_palm @ T_palm_obj)
    return PoseTrack(times, T)


def frame_visuals(length: float = 0.08, radius: float = 0.003) -> tuple[ReplayVisual, ...]:
    """A coordinate frame as three rods from its origin along x (red), y (green), z (blue) [m]."""
    visuals = []
    for axis, rgba in enumerate(AXIS_RGBA):
        rod = trimesh.creation.cylinder(radius=radius, height=length, sections=12)
        rod.apply_translation([0.0, 0.0, 0.5 * length])  # from the origin along +z
        rod.apply_transform(trimesh.geometry.align_vectors([0.0, 0.0, 1.0], np.eye(3)[axis]))
        visuals.append(ReplayVisual(rod, rgba))
    return tuple(visuals)


def robot_pose_scene(robot, q: np.ndarray, *, frames: Sequence[str] | None = None,
                     frame_length: float = 0.08) -> ReplayScene:
    """A still page of the robot in configuration q (n_dof,) with its tool frames (``frames``, default
    every frame of ``robot.tool_frames``) drawn as axes ``frame_length`` [m] long."""
    q = robot.check_q(q)
    Ts_world_link = robot.link_transforms(q)[None]
    bodies = list(_link_bodies(robot, np.zeros(1), Ts_world_link))
    for name in robot.tool_frames if frames is None else frames:
        bodies.append(ReplayBody(body_name(f"frame.{name}"), frame_visuals(frame_length),
                                 PoseTrack.fixed(robot.tool_pose(q, name))))
    return ReplayScene(tuple(bodies))
