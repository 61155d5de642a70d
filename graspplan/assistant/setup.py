"""``graspplan robot setup``: a robot spec proposed from an arm URDF, its tip link and a hand.

Each field of the spec is derived from the URDFs:

- the arm joints: the movable joints from the URDF's root to the tip link, in that order;
- the hand: a hand URDF mounted on a link of the arm (by default the tip) in place of everything
  below that link, or else the arm URDF's own end effector below the tip. Its palm is the deepest
  link above every hand joint;
- the actuators: one per hand joint that mimics no other; a ``<mimic>`` joint follows its leader
  with the mimic's multiplier (a coupled distal joint, a mirrored spread). Actuator limits are the
  joint ranges, divided by the multipliers;
- the fingers: one per branch of the hand below the palm that has movable joints. A finger's
  flexion joints are those whose axes are parallel to the axis of its last joint (the others
  spread or twist it); the actuators of its flexion joints close it, in the sense that moves its
  fingertip towards the other fingertips. Its links are those its flexion joints move;
- the pre-shapes: "wide" opens every finger to the open end of its range, "open" to the URDF's zero
  pose where that is not the closed end (straight fingers), "pinch" closes them from "open" until
  the fingertips are half as spread out; actuators that do not close a finger stay at zero (within
  their range). A hand of three or more fingers with one spread actuator also gets "spherical":
  the spread from which the fingers close from directions most evenly spaced around the approach;
- the tcp: between the fingertips at the pinch pre-shape, its z axis (the approach) pointing from
  the nearest point of the palm's geometry towards them;
- the acceleration limits: a datasheet table of common arms (:mod:`graspplan.assistant.datasheets`)
  or a conservative default;
- the home configuration: the tcp in front of the shoulder pointing down, found by inverse
  kinematics, free of self-collision and with every link above the base plane;
- the allowed-collision matrix: computed (as ``graspplan run`` would) and cached.
"""

from __future__ import annotations

import importlib.util
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
import yaml
from scipy.spatial.transform import Rotation

from graspplan.assistant.datasheets import (
    DEFAULT_ACCELERATION,
    DEFAULT_LINEAR_ACCELERATION,
    ArmDatasheet,
    datasheet_named,
    find_datasheet,
)
from graspplan.assistant.hand_geometry import fingertip_points
from graspplan.assistant.self_collision import SelfCollision
from graspplan.assistant.spec_yaml import spec_yaml
from graspplan.atomic import write_text_atomic
from graspplan.errors import InputError, KinematicsError, RobotError
from graspplan.grasps.ranking import reach_model
from graspplan.robot.registry import robot_from_spec
from graspplan.robot.spec import Actuator, FingerSpec, Frame, HandSpec, Mount, RobotSpec, UrdfSource
from graspplan.robot.urdf import MOVABLE_JOINT_TYPES, UrdfRobot, assemble_urdf, default_cache_dir, parse_urdf
from graspplan.scene.acm import compute_acm
from graspplan.scene.shapes import RobotShapes
from graspplan.schema import parse_model

log = logging.getLogger(__name__)

PARALLEL_AXES_COS = np.cos(np.radians(15.0))
"""Joint axes within 15 degrees of each other count as parallel (flexion joints of one finger)."""
PINCH_SPREAD_RATIO = 0.5
"""The pinch pre-shape closes the fingers until their tips are this much as spread as when open."""
SNAP_APPROACH = np.radians(10.0)
"""An approach within this angle of an axis of the palm link's frame is taken as that axis."""
SPHERICAL_GAIN = np.radians(10.0)
"""A spherical pre-shape is proposed when it spreads the fingertips at least this much more evenly."""
HOME_FORWARD, HOME_UP = 0.4, 0.15
"""The home tcp sits this share of the arm's reach in front of the shoulder and above it."""
HOME_SEEDS = 3
"""Random inverse-kinematics seeds per hand roll, besides the zero pose, for the home pose."""
HOME_HEIGHT_STEP = 0.05
"""Home candidates whose mean arm link heights differ by less than this [m] count as equally high."""
DIGITS = 6  # decimals of the computed values written to the spec (m, rad)


@dataclass(frozen=True)
class JointNote:
    """What the URDF says about a joint, for the spec's comments: kind, limits [rad or m], velocity
    limit [rad/s or m/s] (inf when the URDF gives none)."""

    kind: str
    lower: float
    upper: float
    velocity: float


@dataclass(frozen=True)
class SpecProposal:
    """A proposed robot spec and how each part was found.

    Attributes:
        spec: the spec (validated: it loads).
        path: where it is to be written.
        arm_urdf, hand_urdf: the URDF files used (hand None when the arm carries its own hand).
        root_link: the arm URDF's root link.
        joints: what the URDF says about each joint of the spec (arm and hand).
        datasheet: the table entry the arm's accelerations come from, None for the default.
        home: how the home configuration was found.
        tcp: how the tcp was found.
        acm: the allowed-collision matrix, in a few words.
        warnings: what the user should look at before planning.
    """

    spec: RobotSpec
    path: Path
    arm_urdf: Path
    hand_urdf: Path | None
    root_link: str
    joints: dict[str, JointNote]
    datasheet: ArmDatasheet | None
    home: str
    tcp: str
    acm: str
    warnings: tuple[str, ...] = field(default_factory=tuple)


# -- URDF sources ------------------------------------------------------------------------------------

def urdf_source(text: str, spec_path: Path, option: str) -> tuple[UrdfSource, Path]:
    """A command-line URDF: a file, ``PACKAGE:PATH`` inside an installed Python package (e.g.
    ``pybullet_data:franka_panda/panda.urdf``) or ``DISTRIBUTION:PATH`` among an installed
    distribution's files (e.g. ``example-robot-data:cmeel.prefix/...``). Returns the spec's source
    (a file relative to the spec's folder) and the file."""
    if Path(text).is_file() or ":" not in text:
        path = Path(text).resolve()
        source = UrdfSource(file=os.path.relpath(path, spec_path.resolve().parent))
    else:
        name, inner = text.split(":", 1)
        is_package = name.isidentifier() and importlib.util.find_spec(name) is not None
        source = UrdfSource(package=name, path=inner) if is_package else UrdfSource(distribution=name, path=inner)
    try:
        return source, source.resolve(spec_path, option)
    except RobotError as exc:
        raise RobotError(exc.message, source=text, field=option) from None


# -- the kinematic structure -------------------------------------------------------------------------

def _parent_joints(urdf: UrdfRobot) -> dict:
    return {j.child: j for j in urdf.joints}


def _path_from_root(urdf: UrdfRobot, link: str) -> list:
    """The joints from the root down to ``link``."""
    parents, out = _parent_joints(urdf), []
    while link in parents:
        out.append(parents[link])
        link = parents[link].parent
    return out[::-1]


def _subtree(urdf: UrdfRobot, link: str) -> list[str]:
    """``link`` and every link below it, parents first."""
    out, stack = [], [link]
    while stack:
        name = stack.pop(0)
        out.append(name)
        stack += [j.child for j in urdf.joints if j.parent == name]
    return out


def _check_link(urdf: UrdfRobot, link: str, option: str, what: str) -> None:
    if link not in {lk.name for lk in urdf.links}:
        raise RobotError(f"{what} {link!r} is not a link of the arm URDF; links: "
                         f"{', '.join(lk.name for lk in urdf.links)}", source=urdf.path, field=option)


def arm_chain(urdf: UrdfRobot, tip_link: str) -> tuple[str, ...]:
    """The movable joints from the root to ``tip_link``; RobotError if there is none."""
    _check_link(urdf, tip_link, "--tip", "tip link")
    chain = tuple(j.name for j in _path_from_root(urdf, tip_link) if j.kind in MOVABLE_JOINT_TYPES)
    if not chain:
        raise RobotError(f"no movable joint between the root link {urdf.root!r} and the tip link {tip_link!r}",
                         source=urdf.path, field="--tip")
    return chain


def _rigidly_attached(urdf: UrdfRobot, a: str, b: str) -> bool:
    """Whether links a and b are joined by fixed joints only."""
    path_a, path_b = _path_from_root(urdf, a), _path_from_root(urdf, b)
    common = 0
    while common < min(len(path_a), len(path_b)) and path_a[common] is path_b[common]:
        common += 1
    return all(j.kind == "fixed" for j in path_a[common:] + path_b[common:])


def _palm(urdf: UrdfRobot, hand_joints: list, tip_link: str) -> str:
    """The deepest link above every hand joint; RobotError if a movable joint separates it from the tip."""
    paths = [[j.parent for j in _path_from_root(urdf, joint.parent)] + [joint.parent] for joint in hand_joints]
    palm = urdf.root
    for links in zip(*paths):
        if len(set(links)) > 1:
            break
        palm = links[0]
    if not _rigidly_attached(urdf, palm, tip_link):
        between = [j.name for j in _path_from_root(urdf, palm) if j.kind != "fixed"
                   and j.child in _subtree(urdf, tip_link)]
        raise RobotError(f"movable joints {between} lie between the tip link {tip_link!r} and the palm {palm!r}: "
                         "give a tip link below them", source=urdf.path, field="--tip")
    return palm


def _actuators(urdf: UrdfRobot, hand_joints: list) -> tuple[list[Actuator], list[str]]:
    """One actuator per hand joint that mimics no hand joint; mimic chains resolved to their leader.
    Returns the actuators and notes on mimic tags that cannot be followed."""
    by_name = {j.name: j for j in hand_joints}
    notes = []

    def leader(joint) -> tuple[str, float]:
        ratio, seen = 1.0, {joint.name}
        while joint.mimic is not None and joint.mimic.joint in by_name and joint.mimic.offset == 0.0:
            ratio *= joint.mimic.multiplier
            joint = by_name[joint.mimic.joint]
            if joint.name in seen:
                raise RobotError(f"mimic cycle through {sorted(seen)}", source=urdf.path,
                                 field=f"joint[{joint.name}].mimic")
            seen.add(joint.name)
        return joint.name, ratio

    driven: dict[str, dict[str, float]] = {}
    for joint in hand_joints:
        if joint.mimic is not None and (joint.mimic.offset != 0.0 or joint.mimic.joint not in by_name):
            notes.append(f"{joint.name} mimics {joint.mimic.joint} with an offset or from outside the hand: "
                         "given an actuator of its own")
        name, ratio = leader(joint)
        driven.setdefault(name, {})[joint.name] = ratio
    actuators = []
    for name, joints in driven.items():
        lo, hi = -np.inf, np.inf
        for joint_name, ratio in joints.items():
            joint = by_name[joint_name]
            j_lo, j_hi = (-np.pi, np.pi) if joint.kind == "continuous" else (joint.lower, joint.upper)
            a, b = sorted((j_lo / ratio, j_hi / ratio))
            lo, hi = max(lo, a), min(hi, b)
        if not lo < hi:
            raise RobotError(f"the mimic multipliers of {sorted(joints)} leave no range for {name!r}",
                             source=urdf.path, field=f"joint[{name}].limit")
        actuators.append(Actuator(name=name, lower=float(lo), upper=float(hi), joints=joints))
    return actuators, notes


@dataclass(frozen=True)
class _Finger:
    """A branch below the palm: its name, its movable joints, the actuators of its flexion joints,
    the links they move."""

    name: str
    joints: tuple[str, ...]
    flexion_actuators: tuple[str, ...]
    links: tuple[str, ...]


def _fingers(urdf: UrdfRobot, palm: str, actuators: list[Actuator]) -> list[_Finger]:
    """The branches below the palm that have movable joints, with their flexion actuators and links."""
    actuator_of = {joint: a.name for a in actuators for joint in a.joints}
    with_shapes = {lk.name for lk in urdf.links if lk.collisions}
    parents = _parent_joints(urdf)
    fingers = []
    for root_joint in (j for j in urdf.joints if j.parent == palm):
        links = _subtree(urdf, root_joint.child)
        joints = [parents[lk] for lk in links if parents[lk].kind in MOVABLE_JOINT_TYPES]
        if not joints:
            continue
        depth = {j.name: len(_path_from_root(urdf, j.child)) for j in joints}
        axis_in_palm = {j.name: _axis_in(urdf, palm, j) for j in joints}
        last = max(joints, key=lambda j: depth[j.name])
        flexion = [j for j in joints if abs(axis_in_palm[j.name] @ axis_in_palm[last.name]) >= PARALLEL_AXES_COS]
        moved = set()
        for joint in flexion:
            moved |= set(_subtree(urdf, joint.child))
        fingers.append(_Finger(root_joint.child, tuple(j.name for j in joints),
                               tuple(dict.fromkeys(actuator_of[j.name] for j in flexion)),
                               tuple(lk for lk in links if lk in moved and lk in with_shapes)))
    return fingers


def _axis_in(urdf: UrdfRobot, frame_link: str, joint) -> np.ndarray:
    """A joint's axis in the frame of link ``frame_link`` (an ancestor) at the zero configuration."""
    T = np.eye(4)
    for j in _path_from_root(urdf, joint.child)[len(_path_from_root(urdf, frame_link)):]:
        T = T @ j.T_parent_joint
    return T[:3, :3] @ joint.axis


# -- the proposal ------------------------------------------------------------------------------------

def _zero_in(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    return np.clip(0.0, lower, upper)


def _round(values, lower=-np.inf, upper=np.inf) -> list[float]:
    """Values rounded to DIGITS decimals, kept within [lower, upper] (limits are written exactly)."""
    return [float(v) + 0.0 for v in np.clip(np.round(np.asarray(values, dtype=float), DIGITS), lower, upper)]


def _hand_spec(name: str, palm: str, actuators, fingers: list[_Finger], closing: dict[str, dict[str, float]],
               preshapes: dict[str, list[float]]) -> HandSpec:
    return HandSpec(name=name, palm_link=palm, actuators=actuators,
                    fingers=[FingerSpec(name=f.name, links=list(f.links), closing=closing[f.name]) for f in fingers],
                    preshapes=preshapes)


def _closing_signs(robot, fingers: list[_Finger], u0: np.ndarray) -> tuple[dict[str, dict[str, float]], list[str]]:
    """Per finger, +1 or -1 per flexion actuator: the sense that moves its fingertip towards the other
    fingertips (towards the palm's centre for a one-finger hand), by a central difference at u0."""
    hand = robot.hand
    names = list(hand.actuated_names)
    span = hand.u_upper - hand.u_lower
    closing, notes = {}, []
    for f, finger in enumerate(fingers):
        closing[finger.name] = {}
        for actuator in finger.flexion_actuators:
            k = names.index(actuator)
            h = 1e-3 * span[k]
            U = np.tile(u0, (2, 1))
            U[0, k] = min(u0[k] + h, hand.u_upper[k])
            U[1, k] = max(u0[k] - h, hand.u_lower[k])
            tips = fingertip_points(robot, U)
            others = [g for g in range(len(fingers)) if g != f and np.all(np.isfinite(tips[0, g]))]
            centre = tips[:, others].mean(axis=1) if others else np.zeros((2, 3))
            rate = (np.linalg.norm(tips[0, f] - centre[0]) - np.linalg.norm(tips[1, f] - centre[1])) / (U[0, k] - U[1, k])
            if not np.isfinite(rate) or abs(rate) < 1e-6:
                notes.append(f"finger {finger.name}: actuator {actuator} hardly moves its fingertip at the zero "
                             "pose; closing sense +1 assumed")
                rate = -1.0
            closing[finger.name][actuator] = 1.0 if rate < 0 else -1.0
    return closing, notes


def _preshapes(robot, closing: dict[str, dict[str, float]], u0: np.ndarray) -> dict[str, list[float]]:
    """open, wide and pinch (see the module docstring)."""
    hand = robot.hand
    names = list(hand.actuated_names)
    sense = np.zeros(hand.n_actuated)
    for per_finger in closing.values():
        for actuator, s in per_finger.items():
            sense[names.index(actuator)] = s
    flexing = sense != 0
    closed = np.where(sense > 0, hand.u_upper, hand.u_lower)
    wide = np.where(flexing, np.where(sense > 0, hand.u_lower, hand.u_upper), u0)
    open_ = np.where(flexing & (u0 != closed), u0, wide)
    t = np.linspace(0.0, 1.0, 201)[:, None]
    U = open_ + t * np.where(flexing, closed - open_, 0.0)
    tips = fingertip_points(robot, U)
    tips = tips[:, np.all(np.isfinite(tips[0]), axis=1)]
    spread = np.linalg.norm(tips - tips.mean(axis=1, keepdims=True), axis=2).mean(axis=1)
    below = np.flatnonzero(spread <= PINCH_SPREAD_RATIO * spread[0])
    pinch = U[below[0]] if len(below) and spread[0] > 0 else U[len(U) // 2]
    return {n: _round(u, hand.u_lower, hand.u_upper) for n, u in (("open", open_), ("wide", wide), ("pinch", pinch))}


def _spherical(robot, fingers: list[_Finger], closing: dict[str, dict[str, float]],
               u_open: np.ndarray) -> list[float] | None:
    """For a hand of three or more fingers with one spread actuator (closing no finger, turning
    several): the spread that points the fingers' closing motions most evenly around the tcp's z axis
    (the largest smallest angle between neighbours, seen along z), the rest as ``u_open``; None for
    other hands, or when the spread gains less than SPHERICAL_GAIN over the open pre-shape."""
    hand = robot.hand
    closers = {a for per_finger in closing.values() for a in per_finger}
    spreads = [k for k, a in enumerate(hand.actuated_names) if a not in closers
               and sum(bool(set(robot.hand.joint_names[i] for i in np.flatnonzero(hand.coupling[:, k])) & set(f.joints))
                       for f in fingers) >= 2]
    if len(fingers) < 3 or len(spreads) != 1:
        return None
    k = spreads[0]
    U = np.tile(u_open, (181, 1))
    U[:, k] = np.linspace(hand.u_lower[k], hand.u_upper[k], len(U))
    T_tcp_palm = np.linalg.inv(hand.T_palm_tcp)
    names = list(hand.actuated_names)
    step = np.zeros(hand.n_actuated)
    for per_finger in closing.values():
        for actuator, sense in per_finger.items():
            step[names.index(actuator)] = 1e-3 * sense * (hand.u_upper - hand.u_lower)[names.index(actuator)]
    motion = fingertip_points(robot, U + step, T_tcp_palm) - fingertip_points(robot, U, T_tcp_palm)  # tcp frame
    angles = np.sort(np.arctan2(motion[..., 1], motion[..., 0]), axis=1)
    gaps = np.diff(np.concatenate([angles, angles[:, :1] + 2 * np.pi], axis=1), axis=1).min(axis=1)
    u = U[np.argmax(gaps)].copy()
    u[k] = np.round(u[k], DIGITS)
    base = np.argmin(np.abs(U[:, k] - u_open[k]))
    return _round(u, hand.u_lower, hand.u_upper) if gaps.max() - gaps[base] >= SPHERICAL_GAIN else None


def _tcp(robot, pinch: np.ndarray) -> tuple[Frame, str]:
    """The tcp frame on the palm link: at the fingertips' centroid at the pinch pre-shape, z from the
    nearest point of the palm's collision geometry towards it."""
    hand = robot.hand
    tips = fingertip_points(robot, pinch[None])[0]
    tips = tips[np.all(np.isfinite(tips), axis=1)]
    if not len(tips):
        raise RobotError("no finger has collision geometry: cannot place the tcp between the fingertips",
                         source=robot.urdf_path, field="--hand")
    p_palm_tcp = tips.mean(axis=0)
    palm_meshes = [s.mesh.copy().apply_transform(s.T_link_shape) for s in robot.collision_shapes
                   if s.link == hand.palm_link]
    if palm_meshes:
        palm = trimesh.util.concatenate(palm_meshes)
        p_near = trimesh.proximity.closest_point(palm, p_palm_tcp[None])[0][0]
        if palm.is_watertight and palm.contains(p_palm_tcp[None])[0] or np.linalg.norm(p_palm_tcp - p_near) < 1e-3:
            raise RobotError("the fingertips meet inside the palm's geometry at the pinch pre-shape: cannot "
                             "propose a tcp", source=robot.urdf_path, field="--hand")
        how = "from the nearest point of the palm's collision geometry towards it"
    else:
        p_near = np.zeros(3)
        how = "from the palm link's origin towards it (the palm has no collision geometry)"
    z = (p_palm_tcp - p_near) / np.linalg.norm(p_palm_tcp - p_near)
    axis = np.argmax(np.abs(z))
    if abs(z[axis]) >= np.cos(SNAP_APPROACH):  # a palm axis, up to the mesh's asymmetry
        sign = "+" if z[axis] > 0 else "-"
        z = np.sign(z[axis]) * np.eye(3)[axis]
        how += f" (within {np.degrees(SNAP_APPROACH):.0f} deg of the palm's {sign}{'xyz'[axis]} axis: along it)"
    R = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], z)[:3, :3]
    rpy = Rotation.from_matrix(R).as_euler("xyz")
    frame = Frame(link=hand.palm_link, xyz=_round(p_palm_tcp), rpy=_round(rpy))
    return frame, f"between the fingertips at the pinch pre-shape (their pads' centroid), z {how}"


def _accelerations(urdf: UrdfRobot, arm_joints: tuple[str, ...], hand_joints: list, arm_model: str | None,
                   names: tuple[str, ...]) -> tuple[dict[str, float], ArmDatasheet | None]:
    joints = {j.name: j for j in urdf.joints}
    if arm_model is not None:
        datasheet = datasheet_named(arm_model)
        if datasheet is None or len(datasheet.accelerations) != len(arm_joints):
            raise InputError(f"no datasheet {arm_model!r} for an arm of {len(arm_joints)} joints",
                             field="--arm-model")
    else:
        datasheet = find_datasheet(names, len(arm_joints))

    def default(name: str) -> float:
        return DEFAULT_LINEAR_ACCELERATION if joints[name].kind == "prismatic" else DEFAULT_ACCELERATION

    out = {name: (datasheet.accelerations[i] if datasheet else default(name)) for i, name in enumerate(arm_joints)}
    out.update({j.name: default(j.name) for j in hand_joints})
    return out, datasheet


def _home(robot, self_collision: SelfCollision, rng: np.random.Generator) -> tuple[list[float], str]:
    """A ready pose: the tcp HOME_FORWARD x reach in front of the shoulder and HOME_UP x reach above it,
    pointing down, free of self-collision, every moving link above the base plane. Of the solutions
    found (four hand rolls, each from the zero pose and from HOME_SEEDS random seeds), the one that keeps
    the arm's links highest on average (clear of a table: elbow up), then the best-conditioned one
    (largest manipulability: away from singularities, the wrist not flipped)."""
    reach = reach_model(robot)
    p = reach.p_base_shoulder + reach.radius * np.array([HOME_FORWARD, 0.0, HOME_UP])
    p[1] = 0.0
    arm = robot.arm_indices
    q_moved = robot.q_home.copy()
    q_moved[arm] += 0.1
    moving = np.any(np.abs(robot.link_transforms(q_moved) - robot.link_transforms(robot.q_home)) > 1e-9, axis=(1, 2))
    arm_links = moving & ~np.isin(robot.link_names, robot.hand.link_names)

    def valid(q: np.ndarray) -> bool:
        z = robot.link_transforms(q)[moving, 2, 3]
        return bool(np.all(z >= 0.0)) and not self_collision.in_collision(q)

    def preference(q: np.ndarray) -> tuple[float, float]:
        height = float(np.mean(robot.link_transforms(q)[arm_links, 2, 3]))
        return -round(height / HOME_HEIGHT_STEP), -robot.manipulability(q)

    solutions = []
    for roll in np.arange(4) * np.pi / 2:
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", [np.pi, 0.0, roll]).as_matrix()  # z down
        T[:3, 3] = p
        for k in range(HOME_SEEDS + 1):
            seed = robot.q_home.copy()
            if k:
                seed[arm] = rng.uniform(robot.lower[arm], robot.upper[arm])
            try:
                solutions.append(robot.ik(T, rng=rng, q_seed=seed, is_valid=valid, restarts=10))
            except KinematicsError:
                continue
    where = f"the tcp {reach.radius * HOME_FORWARD:.2f} m in front of the shoulder and {reach.radius * HOME_UP:.2f} m above it"
    if not solutions:
        return _round(robot.q_home[arm]), (f"no self-collision-free inverse kinematics solution puts {where}: "
                                           "this is the zero pose, edit it")
    best = min(solutions, key=preference)
    return _round(best[arm], robot.lower[arm], robot.upper[arm]), (
        f"{where}, approach pointing down, free of self-collision, every link above the base plane, the arm "
        "kept high, best conditioned (inverse kinematics)")


def _mount(arm_urdf: UrdfRobot, tip_link: str, hand: str, out: Path, name: str, mount_link: str | None,
           mount_xyz, mount_rpy, remove_links: tuple[str, ...] | None) -> tuple[Mount, Path, Path, str]:
    """The mount of a hand URDF on the arm, and the assembled URDF: (mount, assembled URDF, hand
    URDF, the hand URDF's robot name)."""
    hand_source, hand_path = urdf_source(hand, out, "--hand")
    hand_urdf = parse_urdf(hand_path)
    mount_link = mount_link or tip_link
    _check_link(arm_urdf, mount_link, "--mount-link", "mount link")
    if not _rigidly_attached(arm_urdf, mount_link, tip_link):
        raise RobotError(f"mount link {mount_link!r} is not rigidly attached to the tip link {tip_link!r}",
                         source=arm_urdf.path, field="--mount-link")
    keep = {j.parent for j in _path_from_root(arm_urdf, tip_link)} | {tip_link}
    if remove_links is None:
        remove_links = tuple(lk for lk in _subtree(arm_urdf, mount_link) if lk not in keep)
    for link in remove_links:
        _check_link(arm_urdf, link, "--remove-links", "link")
        if link in keep:
            raise RobotError(f"cannot remove {link!r}: the arm's tip hangs from it", source=arm_urdf.path,
                             field="--remove-links")
    mount = Mount(hand_urdf=hand_source, parent_link=mount_link, xyz=[float(v) for v in mount_xyz],
                  rpy=[float(v) for v in mount_rpy], remove_links=list(remove_links))
    urdf_path = assemble_urdf(arm_urdf.path, remove_links=tuple(remove_links), hand_path=hand_path,
                              mount_link=mount_link, mount_xyz=tuple(mount.xyz), mount_rpy=tuple(mount.rpy),
                              name=name, cache_dir=default_cache_dir())
    return mount, urdf_path, hand_path, hand_urdf.name


def propose_spec(arm: str, tip_link: str, out: str | os.PathLike, *, hand: str | None = None,
                 mount_link: str | None = None, mount_xyz=(0.0, 0.0, 0.0), mount_rpy=(0.0, 0.0, 0.0),
                 remove_links: tuple[str, ...] | None = None, name: str | None = None,
                 arm_model: str | None = None, seed: int = 0) -> SpecProposal:
    """Propose a robot spec (see the module docstring).

    Args:
        arm: the arm URDF: a file, ``PACKAGE:PATH`` or ``DISTRIBUTION:PATH`` (:func:`urdf_source`).
        tip_link: the arm's last link (its flange); the arm joints end there.
        out: where the spec will be written (``file`` sources are relative to its folder).
        hand: a hand URDF (same forms) mounted on ``mount_link``; None: the arm URDF's own hand
            below the tip.
        mount_link: the arm link the hand is mounted on (default ``tip_link``); it must be rigidly
            attached to the tip.
        mount_xyz, mount_rpy: the hand's root link in ``mount_link`` [m, rad].
        remove_links: arm links removed with the mount (default: everything below the mount link
            but the way to the tip, i.e. the arm's own end effector).
        name: the robot's name (default: the spec file's name).
        arm_model: an entry of the acceleration table, instead of recognising the arm by name.
        seed: seeds the home pose's inverse kinematics.

    Raises:
        RobotError: a URDF that does not parse, an unknown tip or mount link, no movable joint in
            the arm or the hand, ...; naming the file and the option at fault.
    """
    out = Path(out)
    name = name or out.stem
    arm_source, arm_path = urdf_source(arm, out, "ARM_URDF")
    arm_urdf = parse_urdf(arm_path)
    arm_joints = arm_chain(arm_urdf, tip_link)
    if hand is None:
        mount, urdf_path, hand_path, hand_name = None, arm_path, None, None
    else:
        mount, urdf_path, hand_path, hand_name = _mount(arm_urdf, tip_link, hand, out, name, mount_link,
                                                        mount_xyz, mount_rpy, remove_links)
    urdf = parse_urdf(urdf_path)
    below_tip = set(_subtree(urdf, tip_link))
    hand_joints = [j for j in urdf.joints if j.kind in MOVABLE_JOINT_TYPES and j.child in below_tip]
    if not hand_joints:
        raise RobotError("no movable joint below the tip link: give a hand URDF (--hand), or a tip link above "
                         "the arm's own hand", source=hand_path or arm_path, field="--hand" if hand else "--tip")
    palm = _palm(urdf, hand_joints, tip_link)
    hand_name = hand_name or palm
    stray = [j.name for j in urdf.joints if j.kind in MOVABLE_JOINT_TYPES and j.name not in arm_joints
             and j not in hand_joints]
    if stray:
        raise RobotError(f"movable joints {stray} belong neither to the arm (root to tip) nor to the hand: "
                         "graspplan models one arm with one hand", source=urdf_path, field="--tip")
    actuators, warnings = _actuators(urdf, hand_joints)
    fingers = _fingers(urdf, palm, actuators)
    joint_of = {j.name: j for j in urdf.joints}
    arm_lower = np.array([-np.pi if joint_of[n].kind == "continuous" else joint_of[n].lower for n in arm_joints])
    arm_upper = np.array([np.pi if joint_of[n].kind == "continuous" else joint_of[n].upper for n in arm_joints])
    u_lower = np.array([a.lower for a in actuators])
    u_upper = np.array([a.upper for a in actuators])
    u0 = _zero_in(u_lower, u_upper)
    all_joints = (*arm_joints, *(j.name for j in hand_joints))

    def spec_with(hand_spec: HandSpec, tcp: Frame, home, accelerations) -> RobotSpec:
        return RobotSpec(name=name, urdf=arm_source, mount=mount, arm_joints=list(arm_joints),
                         acceleration_limits=accelerations, arm_home=list(home), home_preshape="open",
                         tool_frames={"tcp": tcp, "flange": Frame(link=tip_link)}, hand=hand_spec)

    # 1. the hand's geometry, on a model with placeholder closing senses, pre-shapes and home
    closing = {f.name: {a: 1.0 for a in f.flexion_actuators} for f in fingers}
    for finger in fingers:
        if not finger.flexion_actuators or not finger.links:
            raise RobotError(f"finger {finger.name!r} has no flexion joint moving a link with collision geometry",
                             source=urdf_path, field="--hand" if hand else "--tip")
    placeholder = {n: list(u0) for n in ("open", "wide", "pinch")}
    home0 = _round(_zero_in(arm_lower, arm_upper))
    ones = {n: 1.0 for n in all_joints}
    robot = robot_from_spec(spec_with(_hand_spec(hand_name, palm, actuators, fingers, closing, placeholder),
                                      Frame(link=palm), home0, ones), out)
    closing, notes = _closing_signs(robot, fingers, u0)
    warnings += notes
    preshapes = _preshapes(robot, closing, u0)
    hand_spec = _hand_spec(hand_name, palm, actuators, fingers, closing, preshapes)
    robot = robot_from_spec(spec_with(hand_spec, Frame(link=palm), home0, ones), out)
    tcp, tcp_note = _tcp(robot, np.array(preshapes["pinch"]))
    robot = robot_from_spec(spec_with(hand_spec, tcp, home0, ones), out)
    spherical = _spherical(robot, fingers, closing, np.array(preshapes["open"]))
    if spherical is not None:
        preshapes["spherical"] = spherical
        hand_spec = _hand_spec(hand_name, palm, actuators, fingers, closing, preshapes)
    accelerations, datasheet = _accelerations(urdf, arm_joints, hand_joints, arm_model,
                                              (arm_urdf.name, arm_path.stem))
    # 2. the home pose, on the model with the real tcp (a quick matrix: the final one depends on the home)
    robot = robot_from_spec(spec_with(hand_spec, tcp, home0, accelerations), out)
    quick = compute_acm(robot, RobotShapes.from_robot(robot), n_samples=2000, seed=seed)
    home, home_note = _home(robot, SelfCollision.of(robot, quick), np.random.default_rng(seed))
    # 3. the final spec, its model and its allowed-collision matrix (cached as graspplan run would)
    spec = spec_with(hand_spec, tcp, home, accelerations)
    robot = robot_from_spec(spec, out)
    acm = SelfCollision.of(robot).acm
    counts = {r: sum(v == r for v in acm.reasons.values()) for r in ("adjacent", "default", "always", "never")}
    acm_note = (f"{len(acm.reasons)} link pairs are not checked ({', '.join(f'{r} {n}' for r, n in counts.items())}; "
                f"{acm.n_samples} random configurations), cached in $GRASPPLAN_CACHE/acm (default ~/.cache/graspplan/acm)")
    velocity_missing = [n for n in all_joints if not np.isfinite(joint_of[n].velocity)]
    if velocity_missing:
        warnings.append(f"the URDF gives no velocity limit for {velocity_missing}: set timing.velocity_limits "
                        "in the experiment config")
    notes_of = {n: JointNote(joint_of[n].kind, float(robot.lower[i]), float(robot.upper[i]),
                             float(joint_of[n].velocity)) for i, n in enumerate(robot.joint_names)}
    return SpecProposal(spec, out, arm_path, hand_path, urdf.root, notes_of, datasheet, home_note, tcp_note, acm_note,
                        tuple(warnings))


def write_spec(proposal: SpecProposal, *, force: bool = False, command: str | None = None) -> Path:
    """Write the proposal as a commented spec YAML to ``proposal.path`` (atomically) after checking
    that the text loads back to the same robot. InputError when the file exists and not ``force``."""
    path = proposal.path
    if path.exists() and not force:
        raise InputError("file exists; give --force to overwrite it", source=path, field="--out")
    text = spec_yaml(proposal, command)
    spec = parse_model(RobotSpec, yaml.safe_load(text), source=path)
    if spec != proposal.spec:
        raise RobotError("the written spec does not read back as proposed (a bug in graspplan)", source=path)
    write_text_atomic(path, text)
    log.info("wrote robot spec %s", path)
    return path
