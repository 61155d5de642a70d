"""``graspplan robot check``: what a user must know about a robot spec before planning with it.

The report: the degrees of freedom; forward kinematics against pybullet over random
configurations; the share of random arm configurations in self-collision and the link pairs that
dominate it (and the share of random hand configurations); whether the home configuration is free; inverse kinematics over reachable tcp poses in
front of the robot; the hand's aperture per pre-shape. Problems that would make plans wrong are
listed: a tcp inside the hand's geometry or with its z axis towards the palm, a link that is drawn
but has no collision geometry (planning would pass through it), a finger that cannot touch, hand
couplings that contradict the URDF's mimic tags, a home pose in collision, kinematics that
disagree with pybullet.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import fcl
import numpy as np

from graspplan.assistant.hand_geometry import aperture, fingertip_links
from graspplan.assistant.self_collision import SelfCollision
from graspplan.errors import KinematicsError
from graspplan.robot import load_robot
from graspplan.robot.geometry import fcl_geometry, fcl_transform
from graspplan.scene.acm import random_configurations

FK_TOLERANCE_M = 1e-6
"""Largest accepted difference between numpy and pybullet link poses (entries of the 4x4)."""
IK_MIN_SHARE = 0.5
"""Below this share of reachable poses solved, inverse kinematics is reported as a problem."""
TCP_PROBE_M = 0.01
"""How far along its z axis the tcp is moved to see whether z points away from the palm [m]."""


@dataclass(frozen=True)
class RobotCheck:
    """The findings of :func:`check_robot`.

    Attributes:
        name, spec_path: the robot and its spec file.
        n_dof, n_arm, n_actuated, n_fingers: joints (arm + hand), arm joints, hand actuators, fingers.
        fk_max_error: largest difference between numpy and pybullet link poses over ``fk_samples``
            random configurations (entries of the 4x4 transforms; m for the translations).
        self_collision_share: share of ``collision_samples`` random arm configurations (the hand in
            its home pre-shape, as the planners move it) in self-collision.
        dominant_pairs: the link pairs colliding most often there, with their share of the samples.
        hand_collision_share: share of as many random hand configurations (the arm at home) in
            self-collision: fingers closed into the palm or into each other.
        home_collisions: link pairs colliding in the home configuration (empty: home is free).
        ik_solved, ik_poses: inverse kinematics solved for this many of the reachable tcp poses in
            front of the robot tried.
        apertures: (pre-shape, widest gap between two fingertips [m]) per pre-shape.
        tool_frames: (frame, link) per tool frame.
        problems: what would make plans wrong, one sentence each.
    """

    name: str
    spec_path: Path
    n_dof: int
    n_arm: int
    n_actuated: int
    n_fingers: int
    fk_max_error: float
    fk_samples: int
    self_collision_share: float
    collision_samples: int
    dominant_pairs: tuple[tuple[str, str, float], ...]
    hand_collision_share: float
    home_collisions: tuple[tuple[str, str], ...]
    ik_solved: int
    ik_poses: int
    apertures: tuple[tuple[str, float], ...]
    tool_frames: tuple[tuple[str, str], ...]
    problems: tuple[str, ...]

    @property
    def home_free(self) -> bool:
        return not self.home_collisions


def _point_distance(p: np.ndarray, objects: list[fcl.CollisionObject]) -> float:
    """Distance [m] from point p (3,) to the nearest of ``objects``; <= 0 inside one."""
    probe = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(np.eye(3), p))
    out = np.inf
    for obj in objects:
        if fcl.collide(probe, obj, fcl.CollisionRequest(), fcl.CollisionResult()):
            return 0.0
        out = min(out, fcl.distance(probe, obj, fcl.DistanceRequest(), fcl.DistanceResult()))
    return out


def _tcp_problems(robot) -> list[str]:
    """The tcp inside the hand's geometry at the home pre-shape, or its z axis towards the palm."""
    hand = robot.hand
    T_palm = np.eye(4)
    T_links = hand.link_transforms(hand.contract(robot.q_home[robot.hand_indices]), T_palm)
    placed = {}
    for shape in robot.collision_shapes:
        if shape.link in hand.link_names:
            T = T_links[hand.link_names.index(shape.link)] @ shape.T_link_shape
            placed.setdefault(shape.link, []).append(fcl.CollisionObject(fcl_geometry(shape), fcl_transform(T)))
    T_palm_tcp = hand.T_palm_tcp
    p, z = T_palm_tcp[:3, 3], T_palm_tcp[:3, 2]
    problems = [f"the tcp is inside the collision geometry of {link!r} (at the home pre-shape): it must be the grasp "
                "centre, between the fingertips" for link, objects in placed.items() if _point_distance(p, objects) <= 0]
    palm = placed.get(hand.palm_link, [])
    if palm and not problems:
        ahead, behind = (_point_distance(p + s * TCP_PROBE_M * z, palm) for s in (1.0, -1.0))
        if ahead <= behind:
            problems.append("the tcp's z axis points towards the palm: it must be the approach direction, from the "
                            "palm towards the grasp centre")
    return problems


def _geometry_problems(robot) -> list[str]:
    """Links drawn but not collision-checked; fingers without collision geometry."""
    problems = [f"link {link.name!r} has visual but no collision geometry: planning and physics would pass through it"
                for link in robot.urdf.links if link.visuals and not link.collisions]
    for finger, tip in zip(robot.hand.fingers, fingertip_links(robot)):
        if tip is None:
            problems.append(f"finger {finger.name!r} has no link with collision geometry ({', '.join(finger.link_names)}): "
                            "it can never touch an object")
    return problems


def _coupling_problems(robot) -> list[str]:
    """Hand couplings that contradict the URDF's <mimic> tags (joint = multiplier x leader)."""
    hand = robot.hand
    joints = {j.name: j for j in robot.urdf.joints}
    problems = []
    for i, name in enumerate(hand.joint_names):
        mimic = joints[name].mimic
        if mimic is None or mimic.joint not in hand.joint_names or mimic.offset != 0.0:
            continue
        expected = mimic.multiplier * hand.coupling[hand.joint_names.index(mimic.joint)]
        if not np.allclose(hand.coupling[i], expected, rtol=1e-4, atol=1e-6):
            problems.append(f"hand.actuators: joint {name!r} mimics {mimic.joint!r} x {mimic.multiplier:g} in the URDF, "
                            "but the spec's actuators drive it otherwise")
    return problems


def _ik_trials(robot, self_collision: SelfCollision, rng: np.random.Generator, n_poses: int) -> tuple[int, int]:
    """IK from the home pose for up to ``n_poses`` tcp poses of random self-collision-free
    configurations in front of the robot (x > 0) and above its base (z > 0); the robot's base is
    the world frame."""
    arm = robot.arm_indices
    poses = []
    for _ in range(50):  # rounds of samples, in case few land in front
        Q = np.tile(robot.q_home, (4 * n_poses, 1))
        Q[:, arm] = rng.uniform(robot.lower[arm], robot.upper[arm], size=(len(Q), len(arm)))
        free = ~self_collision.link_pair_hits(Q).any(axis=1)
        for q in Q[free]:
            T = robot.tool_pose(q)
            if len(poses) < n_poses and T[0, 3] > 0.0 and T[2, 3] > 0.0:
                poses.append(T)
        if len(poses) == n_poses:
            break
    solved = 0
    for T in poses:
        try:
            robot.ik(T, rng=rng)
            solved += 1
        except KinematicsError:
            pass
    return solved, len(poses)


def check_robot(spec: str | os.PathLike, *, seed: int = 0, collision_samples: int = 1000, fk_samples: int = 20,
                ik_poses: int = 30) -> RobotCheck:
    """Check the robot ``spec`` (a spec .yaml path or a registered robot name); see the module
    docstring. RobotError for a spec that does not load. Randomness from ``seed``."""
    robot = load_robot(spec)
    rng = np.random.default_rng(seed)
    problems = []
    Q = random_configurations(robot, rng, fk_samples)
    fk_error = max(float(np.max(np.abs(robot.link_transforms(q) - robot.pybullet_link_transforms(q)))) for q in Q)
    if fk_error > FK_TOLERANCE_M:
        problems.append(f"numpy forward kinematics and pybullet disagree by {fk_error:.2g} (more than "
                        f"{FK_TOLERANCE_M:g}): a joint pybullet reads differently")
    self_collision = SelfCollision.of(robot)
    Q = random_configurations(robot, rng, collision_samples)
    Q_arm, Q_hand = np.tile(robot.q_home, (collision_samples, 1)), np.tile(robot.q_home, (collision_samples, 1))
    Q_arm[:, robot.arm_indices] = Q[:, robot.arm_indices]
    Q_hand[:, robot.hand_indices] = Q[:, robot.hand_indices]
    hits = self_collision.link_pair_hits(Q_arm)
    hand_share = float(self_collision.link_pair_hits(Q_hand).any(axis=1).mean())
    shares = hits.mean(axis=0)
    top = np.argsort(-shares, kind="stable")[:3]
    dominant = tuple((*self_collision.link_pairs[k], float(shares[k])) for k in top if shares[k] > 0)
    home = self_collision.colliding_pairs(robot.q_home)
    if home:
        problems.append(f"the home configuration is in self-collision: {', '.join(f'{a}-{b}' for a, b in home)}")
    solved, tried = _ik_trials(robot, self_collision, rng, ik_poses)
    if tried and solved < IK_MIN_SHARE * tried:
        problems.append(f"inverse kinematics solved only {solved} of {tried} reachable poses: check the joint "
                        "limits and the tcp")
    hand = robot.hand
    apertures = tuple((name, aperture(robot, u)) for name, u in hand.preshapes.items())
    if dict(apertures)["open"] < 1e-3:
        problems.append("the fingertips touch at the open pre-shape (aperture below 1 mm)")
    problems += _tcp_problems(robot) + _geometry_problems(robot) + _coupling_problems(robot)
    return RobotCheck(robot.name, robot.spec_path, robot.n_dof, len(robot.arm_indices), hand.n_actuated,
                      len(hand.fingers), fk_error, fk_samples, float(hits.any(axis=1).mean()), collision_samples,
                      dominant, hand_share, home, solved, tried, apertures,
                      tuple((name, robot.tool_frame_link(name)) for name in robot.tool_frames),
                      tuple(problems))


def write_check_page(spec: str | os.PathLike, path: str | os.PathLike) -> Path:
    """The robot at home with its tool frames drawn, as a replay page (static meshcat HTML)."""
    from graspplan.viz import robot_pose_scene, write_replay_html

    robot = load_robot(spec)
    return write_replay_html(robot_pose_scene(robot, robot.q_home), path)
