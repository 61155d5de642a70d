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


def side_grasp_trajectory(scene, *, grasp_offset_m: float = 0.0):
    """transit -> approach -> close -> lift for a horizontal side grasp of the box at its centre.

    The tcp approaches along world +x with the jaws closing along world y; ``grasp_offset_m`` moves
    the grasp point back along -x (far enough, and the jaws close on air).
    """
    robot = scene.robot
    rng = np.random.default_rng(0)
    # tcp axes in world: x = -z (down), y = y (jaw direction), z = +x (approach)
    T_world_grasp = np.eye(4)
    T_world_grasp[:3, :3] = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    T_world_grasp[:3, 3] = scene.target.T_world_obj[:3, 3] - [grasp_offset_m, 0.0, 0.0]
    T_world_pregrasp = T_world_grasp.copy()
    T_world_pregrasp[0, 3] -= 0.10
    T_world_lift = T_world_grasp.copy()
    T_world_lift[2, 3] += LIFT_M

    hand = robot.hand
    q_open = hand.expand(hand.preshapes["open"])
    q_closed = hand.expand(np.array([0.024]))  # jaws at the box faces (2.5 cm from the centre)
    q_pre = robot.ik(T_world_pregrasp, rng=rng, q_hand=q_open)
    q_grasp = robot.ik(T_world_grasp, rng=rng, q_seed=q_pre, q_hand=q_open)
    q_grasp_closed = q_grasp.copy()
    q_grasp_closed[robot.hand_indices] = q_closed
    q_lift = robot.ik(T_world_lift, rng=rng, q_seed=q_grasp_closed, q_hand=q_closed)

    return concatenate([
        min_jerk(robot.q_home, q_pre, 2.0, "transit"),
        min_jerk(q_pre, q_grasp, 1.0, "approach"),
        min_jerk(q_grasp, q_grasp_closed, 0.3, "close"),
        min_jerk(q_grasp_closed, q_lift, 1.0, "lift"),
    ])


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
