"""A scene: the robot with its hand, the target object, the obstacles and their collision world.

The target is given the geometry physics simulates it as (:func:`graspplan.geometry.simulated_mesh`:
a mesh target as its convex parts, a concave one decomposed), so that planning, grasp analysis and
physics work on one geometry, and the plane it rests on (:func:`graspplan.scene.support.support_plane`).
Its centre of mass stays the file's mesh's (uniform density).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from graspplan.errors import RobotError, SceneError
from graspplan.schema import load_yaml_model
from graspplan.scene.collision import CollisionWorld
from graspplan.scene.objects import SceneObject, build_object, transform_from_pose
from graspplan.scene.geometry import MESH_COLLISION_MARGIN_M, distance, penetration_depth, placed_fcl_object
from graspplan.scene.schema import SceneSpec

if TYPE_CHECKING:
    from graspplan.robot import Hand, RobotModel

log = logging.getLogger(__name__)

# The target may rest on an obstacle (depth 0) but not start inside one by more than this [m].
START_PENETRATION_TOL_M = 1e-3
# A gap this much below the collision margin [m] is the margin itself, rounded (poses to 1 um).
_MARGIN_ROUNDING_M = 1e-5


@dataclass(frozen=True, eq=False)
class Scene:
    """A loaded scene.

    Attributes:
        name: the scene's name (from the file).
        path: the scene file.
        robot: the :class:`graspplan.robot.RobotModel` (arm + hand) placed at the scene's base pose.
        hand: ``robot.hand``.
        target: the object to grasp.
        obstacles: everything else.
        collision: the :class:`CollisionWorld` over robot, obstacles and target.
        q_start: (n_dof,) start configuration [rad, m].
    """

    name: str
    path: Path
    robot: RobotModel
    hand: Hand
    target: SceneObject
    obstacles: tuple[SceneObject, ...]
    collision: CollisionWorld
    q_start: np.ndarray


def _check_target_free(target: SceneObject, obstacles: list[SceneObject], source) -> None:
    """Raise SceneError when the target starts inside an obstacle (resting contact is fine).

    Obstacles may overlap each other (a shelf's boards and walls, a bin's sides): they never move,
    so an overlap changes nothing; it is logged at debug level only.
    """
    for i, obstacle in enumerate(obstacles):
        depth = penetration_depth(target, obstacle)
        if depth > START_PENETRATION_TOL_M:
            raise SceneError(
                f"object '{target.name}' starts inside '{obstacle.name}' (obstacles[{i}]) by {depth * 1000:.1f} mm",
                source=source,
                field="target",
            )
    if log.isEnabledFor(logging.DEBUG):
        for i, a in enumerate(obstacles):
            for b in obstacles[i + 1 :]:
                depth = penetration_depth(a, b)
                if depth > START_PENETRATION_TOL_M:
                    log.debug("%s: obstacles '%s' and '%s' overlap by %.1f mm", source, a.name, b.name, depth * 1000)


def _warn_within_margin(target: SceneObject, obstacles: list[SceneObject], source) -> None:
    """Warn when a mesh target starts nearer an obstacle than pybullet's collision margin: the
    physics verdict would find it up to that deep inside the obstacle before anything moves, a
    reading at its 1 mm tolerance that fails or passes on rounding (the shipped and generated
    targets stand 1 mm above their supports for this reason)."""
    if target.primitive is not None:
        return
    placed = placed_fcl_object(target)
    for i, obstacle in enumerate(obstacles):
        gap = distance(placed, placed_fcl_object(obstacle))
        if gap < MESH_COLLISION_MARGIN_M - _MARGIN_ROUNDING_M:
            log.warning("%s: target: the mesh '%s' starts %.2f mm from '%s' (obstacles[%d]), nearer than pybullet's "
                        "%.0f mm collision margin: the physics verdict may find it overlapping before anything "
                        "moves; raise it to %.0f mm above", source, target.name, gap * 1000,
                        obstacle.name, i, MESH_COLLISION_MARGIN_M * 1000, MESH_COLLISION_MARGIN_M * 1000)


def load_scene(path: str | os.PathLike, robot: str | None = None) -> Scene:
    """Load a scene file.

    Args:
        path: a scene YAML file (see :mod:`graspplan.scene.schema`).
        robot: a registered robot name overriding the file's (so one scene serves every hand);
            None uses the robot the file names.

    Raises:
        ConfigError: missing file, broken YAML, unknown keys or wrong types (naming the key path).
        SceneError: missing mesh, a bad q_start, or the target starting inside an obstacle.
        RobotError: unknown robot (listing the registered ones) or a URDF that cannot be loaded.
    """
    from graspplan.robot import load_robot

    path = Path(path)
    spec = load_yaml_model(SceneSpec, path)
    base_dir = path.parent
    target = build_object(spec.target, base_dir=base_dir, source=path, field="target")
    obstacles = [
        build_object(o, base_dir=base_dir, source=path, field=f"obstacles[{i}]")
        for i, o in enumerate(spec.obstacles)
    ]
    _check_target_free(target, obstacles, path)
    target = _as_simulated(target, obstacles)
    _warn_within_margin(target, obstacles, path)
    robot_name = spec.robot if robot is None else robot
    try:
        robot_model = load_robot(robot_name, T_world_base=transform_from_pose(spec.base))
    except RobotError as exc:
        # keep the robot's own file and field (e.g. a missing URDF named in the robot spec)
        detail = str(exc) if exc.source else exc.message
        raise RobotError(detail, source=path, field="robot" if robot is None else None) from None
    q_start = _check_q_start(spec.q_start, robot_model, path)
    world = CollisionWorld(robot_model, obstacles, target)
    if world.in_collision(q_start):
        log.warning("%s: q_start is in collision: %s", path, world.colliding_pairs(q_start))
    return Scene(
        name=spec.name,
        path=path,
        robot=robot_model,
        hand=robot_model.hand,
        target=target,
        obstacles=tuple(obstacles),
        collision=world,
        q_start=q_start,
    )


def _as_simulated(target: SceneObject, obstacles: list[SceneObject]) -> SceneObject:
    """The target with the geometry physics simulates (a primitive is itself) and its support plane."""
    from graspplan.geometry import simulated_mesh
    from graspplan.scene.support import support_plane

    if target.primitive is None:
        target = replace(target, mesh=simulated_mesh(target.mesh))
    return replace(target, support=support_plane(target, obstacles))


def _check_q_start(q_start, robot, source) -> np.ndarray:
    if q_start is None:
        return np.array(robot.q_home, dtype=float)
    q = np.asarray(q_start, dtype=float)
    if q.shape != (robot.n_dof,):
        raise SceneError(
            f"expected {robot.n_dof} joint values for robot '{robot.name}', got {q.size}",
            source=source,
            field="q_start",
        )
    outside = np.flatnonzero((q < robot.lower) | (q > robot.upper))
    if outside.size:
        names = ", ".join(robot.joint_names[i] for i in outside)
        raise SceneError(f"outside the joint limits: {names}", source=source, field="q_start")
    return q
