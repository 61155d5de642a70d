"""Shared fixtures: a box on a table and timed side-grasp trajectories for the Panda gripper."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from graspplan.scene import load_scene
from graspplan.timing import Segment, Trajectory, concatenate

BOX_SCENE = Path(__file__).with_name("box_on_table.yaml")
CONTROL_RATE_HZ = 100.0
LIFT_M = 0.10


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
                     pushes: bool = False) -> Trajectory:
    """transit -> approach -> close -> lift: from q_home to 10 cm back along the approach, in to
    the grasp pose of the tcp, close to the hand values ``u_closed`` (default: the pinch
    pre-shape), then 10 cm straight up. Joint-space straight segments with min-jerk timing."""
    robot, hand = scene.robot, scene.robot.hand
    rng = np.random.default_rng(0)
    T_world_pre = T_world_grasp.copy()
    T_world_pre[:3, 3] -= 0.10 * T_world_grasp[:3, 2]
    T_world_lift = T_world_grasp.copy()
    T_world_lift[2, 3] += LIFT_M
    q_open = hand.expand(hand.preshapes["open"])
    q_closed = hand.expand(hand.preshapes["pinch"] if u_closed is None else u_closed)
    q_pre = robot.ik(T_world_pre, rng=rng, q_hand=q_open)
    q_grasp = robot.ik(T_world_grasp, rng=rng, q_seed=q_pre, q_hand=q_open)
    q_grasp_closed = q_grasp.copy()
    q_grasp_closed[robot.hand_indices] = q_closed
    q_lift = robot.ik(T_world_lift, rng=rng, q_seed=q_grasp_closed, q_hand=q_closed)
    trajectory = concatenate([
        min_jerk(robot.q_home, q_pre, 2.0, "transit"),
        min_jerk(q_pre, q_grasp, 1.0, "approach"),
        min_jerk(q_grasp, q_grasp_closed, 0.3, "close"),
        min_jerk(q_grasp_closed, q_lift, 1.0, "lift"),
    ])
    if not pushes:
        assert_target_untouched_until_close(scene, trajectory)
    return trajectory


def min_jerk(q_from, q_to, duration_s: float, label: str) -> Trajectory:
    """A rest-to-rest straight joint-space motion with the minimum-jerk time law, at CONTROL_RATE_HZ."""
    t = np.linspace(0.0, duration_s, int(round(duration_s * CONTROL_RATE_HZ)) + 1)
    s = t / duration_s
    r = 10 * s**3 - 15 * s**4 + 6 * s**5
    rd = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s
    rdd = (60 * s - 180 * s**2 + 120 * s**3) / duration_s**2
    dq = np.asarray(q_to) - np.asarray(q_from)
    return Trajectory(
        t=t, q=q_from + np.outer(r, dq), qd=np.outer(rd, dq), qdd=np.outer(rdd, dq),
        segments=(Segment(label, 0, t.size - 1),),
    )
