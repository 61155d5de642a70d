"""Shared fixtures: a box on a table and timed side-grasp trajectories for the Panda gripper."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspplan.scene import load_scene
from graspplan.timing import Trajectory, concatenate, time_optimal

BOX_SCENE = Path(__file__).with_name("box_on_table.yaml")
CONTROL_RATE_HZ = 100.0
LIFT_M = 0.10
SPEED = 1.0  # fraction of the joint velocity and acceleration limits the test motions use


@pytest.fixture(scope="session")
def box_scene():
    return load_scene(BOX_SCENE)


@pytest.fixture(scope="session")
def box_scene_barrett():
    return load_scene(BOX_SCENE, robot="panda_barrett")


def assert_target_untouched_until_close(scene, trajectory) -> None:
    """The test motions must not push the target before the hand closes (checked with fcl)."""
    close = trajectory.segment("close")
    for i in range(close.start + 1):
        pairs = scene.collision.colliding_pairs(trajectory.q[i]) if scene.collision.in_collision(trajectory.q[i]) else ()
        assert not [pair for pair in pairs if scene.target.name in pair], (i, pairs)


# tcp axes (columns) in world: approach (tcp z) along +x with tcp y along world y; or straight down.
R_SIDE = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
R_TOP = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def side_grasp_trajectory(scene, *, grasp_offset_m: float = 0.0, pushes: bool = False) -> Trajectory:
    """The Panda's jaws (closing along world y) grasp the target origin from the side (along +x);
    ``grasp_offset_m`` moves the grasp back along -x (far enough, and the jaws close on air; a
    negative offset drives the palm into the target, which ``pushes`` must then admit)."""
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = R_SIDE
    T_world_grasp[:3, 3] = scene.target.T_world_obj[:3, 3] - [grasp_offset_m, 0.0, 0.0]
    return grasp_trajectory(scene, T_world_grasp, pushes=pushes)


def grasp_trajectory(scene, T_world_grasp: np.ndarray, *, u_closed: np.ndarray | None = None,
                     pushes: bool = False, via_height_m: float | None = None, speed: float = SPEED) -> Trajectory:
    """transit -> approach -> close -> lift: from q_home to 10 cm back along the approach (through
    a point ``via_height_m`` above that if given), in to the grasp pose of the tcp, close to the
    hand values ``u_closed`` (default: the pinch pre-shape), then 10 cm straight up. Joint-space
    straight segments, each timed time-optimally (toppra) within ``speed`` times the joint limits."""
    robot, hand = scene.robot, scene.robot.hand
    rng = np.random.default_rng(0)
    T_world_pre = T_world_grasp.copy()
    T_world_pre[:3, 3] -= 0.10 * T_world_grasp[:3, 2]
    T_world_lift = T_world_grasp.copy()
    T_world_lift[2, 3] += LIFT_M
    q_open = hand.expand(hand.preshapes["open"])
    q_closed = hand.expand(hand.preshapes["pinch"] if u_closed is None else u_closed)
    q_pre = robot.ik(T_world_pre, rng=rng, q_hand=q_open)
    transit = [robot.q_home, q_pre]
    if via_height_m is not None:
        T_world_via = T_world_pre.copy()
        T_world_via[2, 3] += via_height_m
        transit.insert(1, robot.ik(T_world_via, rng=rng, q_seed=q_pre, q_hand=q_open))
    q_grasp = robot.ik(T_world_grasp, rng=rng, q_seed=q_pre, q_hand=q_open)
    q_grasp_closed = q_grasp.copy()
    q_grasp_closed[robot.hand_indices] = q_closed
    q_lift = robot.ik(T_world_lift, rng=rng, q_seed=q_grasp_closed, q_hand=q_closed)
    v, a = robot.velocity_limits, robot.acceleration_limits

    def timed(*waypoints, label):
        return time_optimal(waypoints, speed * v, speed * a, control_rate_hz=CONTROL_RATE_HZ, label=label)

    trajectory = concatenate([
        timed(*transit, label="transit"),
        timed(q_pre, q_grasp, label="approach"),
        timed(q_grasp, q_grasp_closed, label="close"),
        timed(q_grasp_closed, q_lift, label="lift"),
    ])
    if not pushes:
        assert_target_untouched_until_close(scene, trajectory)
    return trajectory
