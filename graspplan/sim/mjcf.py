"""The simulated scene written as a MuJoCo model (MJCF), the same problem the pybullet world poses.

:func:`build_mjcf` turns the robot, the target and the obstacles into one MJCF document with what
:class:`~graspplan.sim.bullet_world.BulletWorld` gives pybullet:

- **Bodies**: one body per URDF link of ``robot.urdf_path``, nested as the URDF tree (a fixed joint is
  a child body without a joint, so every link keeps its own frame), the root welded to the world at
  ``robot.T_world_base``; the target is a free body whose frame is the object frame; the obstacles
  are static bodies.
- **Geometry**: the robot's collision shapes as :class:`~graspplan.robot.RobotModel` has them
  (primitives as primitives, a mesh as its convex hull); the target and the obstacles as their exact
  primitive, else as the convex parts of :func:`graspplan.geometry.convex_parts` (a hull per convex
  connected part, a convex decomposition of a concave one: what BulletWorld builds for the dynamic
  target; MuJoCo collides meshes by their convex hulls in any case).
- **Inertia**: the URDF ``<inertial>`` of every link; the target's from its mesh (uniform density)
  scaled to its mass, about its centre of mass, as BulletWorld computes it.
- **Friction**: pybullet multiplies the two bodies' coefficients, MuJoCo takes the larger. Every
  geom pair that may touch is therefore an explicit ``<pair>`` carrying the product of the two
  bodies' pybullet coefficients (lateral and spinning): hand links 1 (as BulletWorld sets them, so a
  hand-object contact has the object's own friction), other links their URDF ``<contact>`` value or
  pybullet's default 0.5, the target its friction and torsional friction, an obstacle its friction.
  A pair with spinning friction has ``condim`` 4 (torsional friction, the soft-finger contact),
  others 3. No other geom pairs collide (``contype = conaffinity = 0``): the robot does not collide
  with itself except for the hand's links that are not adjacent (hand self-collision).
- **Actuation**: pybullet's ``POSITION_CONTROL`` motor is a velocity constraint whose force is
  bounded by the motor's, and so is the gear BulletWorld couples hand joints with; MuJoCo's dry
  friction on a tendon (``frictionloss``) is exactly such a constraint towards zero tendon
  velocity. So each :class:`Motor` is a fixed tendon ``s - r`` between the coordinate s it drives and
  a reference coordinate r (a hinge of its own, no geometry, so heavy that the motor cannot move
  it), with friction loss equal to the motor's force bound: with r's velocity set to the motor's
  target velocity before a step, the solver drives s at that velocity, together with the contacts,
  with a force no larger than the bound, as pybullet's solver does. There is one motor per arm joint
  (s = q_j, bounded by the joint's URDF effort) and one per actuated coordinate u_k of the hand
  spec, on ``s = sum_j coupling[j, k] q_j``, so that its force f puts ``coupling[j, k] * f`` on each
  joint it drives (the transmission :func:`~graspplan.sim.world.actuator_effort_limits` assumes).
  The joints an actuator drives are tied to its leading joint (the largest ratio) by gears, motors
  on ``s = q_follower - (c_follower / c_leader) q_leader`` with target 0 and BulletWorld's gear
  force bound and position gain, so ``q_hand = coupling @ u`` holds while the fingers squeeze.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from graspplan.errors import RobotError
from graspplan.geometry import convex_parts
from graspplan.robot.urdf import parse_floats, parse_origin, parse_urdf
from graspplan.sim.bullet_world import GEAR_ERP, GEAR_MAX_FORCE
from graspplan.sim.world import actuator_effort_limits
from graspplan.tolerances import TOL

log = logging.getLogger(__name__)

TARGET_BODY = "target"
# Lateral friction pybullet gives a URDF link without a <contact> element.
PYBULLET_DEFAULT_FRICTION = 0.5
# Lateral and spinning friction BulletWorld gives every hand link (pybullet multiplies coefficients).
HAND_FRICTION = 1.0
# Contact softness: MuJoCo's constraint time constant and damping ratio (solref) and impedance
# (solimp). The time constant is the smallest MuJoCo accepts at a step (twice the step), the stiffest
# contact it integrates stably; the impedance rises from 0.95 to 0.99 within 1 mm of penetration.
SOLREF_STEPS = 2.0
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
# Motors, gears and joint limits are as stiff as MuJoCo allows (impedance 0.9999): within its force
# bound a motor holds its velocity as pybullet's rigid motor constraint does, and a gear holds a
# Barrett distal joint within 0.2 mrad of its coupling while the finger squeezes (0.99 let it lag by
# 8 mrad).
MOTOR_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
# Inertia of a motor's reference coordinate [kg m^2]: the largest motor force moves it by a
# negligible amount in a step (and its velocity is set anew before every step).
REFERENCE_INERTIA = 1e4
# MuJoCo's friction, like its contacts, is soft: under a steady tangential load a static contact
# creeps. pybullet's friction is a hard constraint (and BulletWorld anchors the target's), so a
# grasp that holds there would slowly slide here. A ratio of frictional to normal impedance above 1
# (MuJoCo's impratio, default 1, meant for elliptic cones) makes friction "harder" than the normal
# force, against slip, without changing the friction coefficient.
FRICTION_IMPEDANCE_RATIO = 10.0
# The constraint solver's tolerance (MuJoCo's default 1e-8): its measure weighs motions by their
# inertia, so at the default it stops before it has settled the light finger links (a Barrett
# distal link, 2e-5 kg m^2, then slips 10 mrad off its coupling in a step); at 1e-12 they stay within
# 0.5 mrad.
SOLVER_TOLERANCE = 1e-12
# pybullet's default position gain of POSITION_CONTROL: the share of the position error a motor
# aims to remove per step.
POSITION_GAIN = 0.1


def robot_body(link: str) -> str:
    """MuJoCo body name of a robot link (also its label in a Penetration)."""
    return f"robot:{link}"


def obstacle_body(name: str) -> str:
    """MuJoCo body name of an obstacle (also its label in a Penetration)."""
    return f"obstacle:{name}"


def arm_motor(joint: str) -> str:
    """MuJoCo name of an arm joint's motor: its tendon, reference body and reference joint."""
    return f"motor:arm:{joint}"


def hand_motor(actuator: str) -> str:
    """MuJoCo name of a hand actuated coordinate's motor: its tendon, reference body and joint."""
    return f"motor:hand:{actuator}"


def gear_motor(joint: str) -> str:
    """MuJoCo name of the gear that ties a coupled hand joint to its actuator's leading joint."""
    return f"motor:gear:{joint}"


@dataclass(frozen=True)
class Motor:
    """A motor: it drives ``s = sum_i coefficients[i] * q(joints[i])`` at the velocity
    ``sd* + position_gain * (s* - s) / dt`` with a force no larger than ``force_bound``.

    Attributes:
        name: its MuJoCo tendon, reference body and reference joint.
        joints, coefficients: the joints s is made of and their weights.
        force_bound: [N m or N] (a hand motor's changes with each command).
        position_gain: share of the position error aimed to be removed per step (unit-free).
    """

    name: str
    joints: tuple[str, ...]
    coefficients: tuple[float, ...]
    force_bound: float
    position_gain: float


@dataclass(frozen=True, eq=False)
class LinkDynamics:
    """What a URDF link gives the simulation beyond its geometry.

    Attributes:
        mass: [kg] (0 when the link has no ``<inertial>``).
        T_link_inertial: (4, 4) the inertial frame in the link frame.
        inertia: (3, 3) inertia tensor about the centre of mass in the inertial frame [kg m^2].
        lateral_friction, spinning_friction: pybullet's coefficients from ``<contact>`` (unit-free,
            and [m]), None where the URDF gives none.
    """

    mass: float
    T_link_inertial: np.ndarray
    inertia: np.ndarray
    lateral_friction: float | None
    spinning_friction: float | None


def urdf_link_dynamics(path: str | Path) -> dict[str, LinkDynamics]:
    """Mass, inertia and contact friction of every link of a URDF, by link name (the parts of a
    link :func:`~graspplan.robot.urdf.parse_urdf` leaves out), read with its number parsers.

    Raises:
        RobotError: a malformed ``<inertial>`` or ``<contact>`` (naming the file and the element).
    """
    path = Path(path)
    root = ET.parse(path).getroot()
    out = {}
    for link in root.findall("link"):
        name = link.get("name")
        field = f"link[{name}]"
        inertial = link.find("inertial")
        mass, T, inertia = 0.0, np.eye(4), np.zeros((3, 3))
        if inertial is not None:
            T = parse_origin(inertial.find("origin"), path, f"{field}.inertial")
            mass_elem = inertial.find("mass")
            mass = float(parse_floats(None if mass_elem is None else mass_elem.get("value"), 1, path,
                                      f"{field}.inertial.mass.value")[0])
            if mass < 0.0:
                raise RobotError(f"negative mass {mass}", source=path, field=f"{field}.inertial.mass.value")
            tensor = inertial.find("inertia")
            i = {key: float(parse_floats(None if tensor is None else tensor.get(key), 1, path,
                                         f"{field}.inertial.inertia.{key}", default="0")[0])
                 for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                                [i["ixz"], i["iyz"], i["izz"]]])
        contact = link.find("contact")
        coefficients = []
        for tag in ("lateral_friction", "spinning_friction"):
            elem = None if contact is None else contact.find(tag)
            coefficients.append(None if elem is None else
                                float(parse_floats(elem.get("value"), 1, path, f"{field}.contact.{tag}.value")[0]))
        out[name] = LinkDynamics(mass, T, inertia, *coefficients)
    return out


def physical_inertia(inertia: np.ndarray, link: str) -> np.ndarray:
    """The inertia tensor (3, 3) [kg m^2], with its largest principal moment lowered to the sum of
    the other two where it exceeds it (no rigid body has such an inertia: MuJoCo refuses it, and
    pybullet zeroes it, where BulletWorld gives the link its collision geometry's inertia instead,
    so the two engines differ on such links). Logged, naming the link."""
    moments, axes = np.linalg.eigh(inertia)
    if moments[0] + moments[1] >= moments[2]:
        return inertia
    moments[2] = (moments[0] + moments[1]) * (1.0 - 1e-6)  # a hair below: MuJoCo's own check rounds too
    log.warning("link %s: principal moments of inertia %s violate I1 + I2 >= I3; the largest is lowered to %.3g "
                "kg m^2 for MuJoCo", link, np.array2string(np.linalg.eigvalsh(inertia), precision=3), moments[2])
    return axes @ np.diag(moments) @ axes.T


@dataclass(frozen=True, eq=False)
class Shape:
    """One geom: kind "box" | "sphere" | "cylinder" | "capsule" | "mesh", params as
    :class:`~graspplan.robot.geometry.LinkShape` has them (full box extents; radius; radius and
    length of the cylindrical part), the convex mesh for "mesh", and its pose in the body frame."""

    kind: str
    params: tuple[float, ...]
    mesh: trimesh.Trimesh | None
    T_body_shape: np.ndarray


def object_shapes(obj) -> list[Shape]:
    """The geoms of a scene object in its frame: its exact primitive, else the convex parts of its
    mesh (:func:`graspplan.geometry.convex_parts`: a hull per convex connected part, a convex
    decomposition of a concave one), the parts BulletWorld builds the dynamic target from. A static
    obstacle gets the same parts (MuJoCo collides meshes by their convex hulls; pybullet keeps a
    static obstacle's exact triangles)."""
    if obj.primitive is not None:
        return [Shape(obj.primitive.kind, tuple(obj.primitive.params), None, np.eye(4))]
    return [Shape("mesh", (), part, np.eye(4)) for part in convex_parts(obj.mesh)]


def _num(x: float) -> str:
    return repr(float(x))


def _nums(values) -> str:
    return " ".join(map(repr, np.ravel(np.asarray(values, dtype=float)).tolist()))


def _quat(R: np.ndarray) -> str:
    """MuJoCo quaternion [w, x, y, z] of a rotation matrix."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return _nums(q)


def _full_inertia(I: np.ndarray) -> str:
    """MJCF ``fullinertia`` (Ixx Iyy Izz Ixy Ixz Iyz) of a (3, 3) inertia tensor [kg m^2]."""
    return _nums([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def _pose(elem: ET.Element, T: np.ndarray) -> None:
    elem.set("pos", _nums(T[:3, 3]))
    elem.set("quat", _quat(T[:3, :3]))


class _Writer:
    """Accumulates the MJCF document: assets, bodies and their geoms."""

    def __init__(self, params):
        self.root = ET.Element("mujoco", model="graspplan")
        ET.SubElement(self.root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
        dt = params.time_step_s
        option = ET.SubElement(
            self.root, "option", timestep=_num(dt), gravity=_nums([0.0, 0.0, -params.gravity_mps2]),
            iterations=str(params.solver_iterations), integrator="implicitfast", cone="elliptic",
            impratio=_num(FRICTION_IMPEDANCE_RATIO),
            tolerance=_num(SOLVER_TOLERANCE),
        )
        ET.SubElement(option, "flag", warmstart="enable")
        self.asset = ET.SubElement(self.root, "asset")
        self.worldbody = ET.SubElement(self.root, "worldbody")
        self.contact = ET.SubElement(self.root, "contact")
        self.tendon = ET.SubElement(self.root, "tendon")
        self.solref = _nums([SOLREF_STEPS * dt, 1.0])
        self.geoms: dict[str, list[str]] = {}  # body name -> its geom names

    def geom(self, body: ET.Element, body_name: str, shape: Shape) -> None:
        names = self.geoms.setdefault(body_name, [])
        name = f"{body_name}/{len(names)}"
        names.append(name)
        geom = ET.SubElement(body, "geom", name=name, contype="0", conaffinity="0")
        _pose(geom, shape.T_body_shape)
        p = shape.params
        if shape.kind == "box":
            geom.set("type", "box")
            geom.set("size", _nums(0.5 * np.asarray(p)))
        elif shape.kind == "sphere":
            geom.set("type", "sphere")
            geom.set("size", _num(p[0]))
        elif shape.kind in ("cylinder", "capsule"):
            geom.set("type", shape.kind)
            geom.set("size", _nums([p[0], 0.5 * p[1]]))
        else:
            mesh_name = f"mesh:{name}"
            ET.SubElement(self.asset, "mesh", name=mesh_name, vertex=_nums(shape.mesh.vertices))
            geom.set("type", "mesh")
            geom.set("mesh", mesh_name)

    def motor(self, motor: Motor) -> None:
        """The tendon ``s - r`` against the motor's reference hinge r, with friction loss equal to
        the motor's force bound (see the module docstring)."""
        body = ET.SubElement(self.worldbody, "body", name=motor.name)
        ET.SubElement(body, "joint", name=motor.name, type="hinge", axis="0 0 1", armature=_num(REFERENCE_INERTIA))
        # the centre of mass on the hinge axis: gravity never turns it
        ET.SubElement(body, "inertial", pos="0 0 0", mass="1", diaginertia="1 1 1")
        tendon = ET.SubElement(self.tendon, "fixed", name=motor.name, frictionloss=_num(motor.force_bound),
                               solreffriction=self.solref, solimpfriction=_nums(MOTOR_SOLIMP))
        for joint, coefficient in zip(motor.joints, motor.coefficients):
            ET.SubElement(tendon, "joint", joint=joint, coef=_num(coefficient))
        ET.SubElement(tendon, "joint", joint=motor.name, coef="-1")

    def pair(self, geom1: str, geom2: str, lateral: float, spinning: float) -> None:
        if lateral <= TOL.zero:
            condim, friction = "1", [0.0, 0.0, 0.0, 0.0, 0.0]
        else:
            condim = "4" if spinning > TOL.zero else "3"
            friction = [lateral, lateral, max(spinning, 0.0), 0.0, 0.0]
        ET.SubElement(self.contact, "pair", geom1=geom1, geom2=geom2, condim=condim, friction=_nums(friction),
                      solref=self.solref, solimp=_nums(CONTACT_SOLIMP))


@dataclass(frozen=True)
class MjcfScene:
    """An MJCF document of a scene and what the world needs to read it back.

    Attributes:
        xml: the document.
        penetration_pairs: geom name pairs whose signed distance
            :meth:`~graspplan.sim.mujoco_world.MujocoWorld.penetrations` checks: robot-target,
            robot-obstacle, target-obstacle, and the hand's links that are not adjacent.
        arm_motors: one per arm joint, in ``robot.arm_indices`` order (s = q_j).
        hand_motors: one per actuated coordinate u_k, in ``hand.actuated_names`` order; its
            coordinate is ``sum_j coupling[j, k]^2 * u_k`` when the coupling holds.
        gears: the couplings' gears (target s* = 0).
    """

    xml: str
    penetration_pairs: tuple[tuple[str, str], ...]
    arm_motors: tuple[Motor, ...]
    hand_motors: tuple[Motor, ...]
    gears: tuple[Motor, ...]


def build_mjcf(robot, target, obstacles, params) -> MjcfScene:
    """The MJCF document of the robot (fixed base), the target (free) and the obstacles (static).

    Args:
        robot: a :class:`graspplan.robot.RobotModel`.
        target: a :class:`graspplan.scene.SceneObject` with positive mass.
        obstacles: scene objects held fixed.
        params: a :class:`~graspplan.sim.world.WorldParams` (step, gravity, solver iterations).

    Raises:
        RobotError: the URDF lacks a joint the robot model names, or has a malformed inertial.
    """
    writer = _Writer(params)
    urdf = parse_urdf(robot.urdf_path)
    dynamics = urdf_link_dynamics(robot.urdf_path)
    hand_links = frozenset(robot.hand.link_names)
    movable = {name for name in robot.joint_names}
    missing = sorted(movable - {j.name for j in urdf.joints})
    if missing:
        raise RobotError(f"joints {missing} not in the URDF", source=robot.urdf_path)
    shapes_of: dict[str, list[Shape]] = {}
    for shape in robot.collision_shapes:
        shapes_of.setdefault(shape.link, []).append(
            Shape("mesh" if shape.kind == "convex" else shape.kind, shape.params,
                  shape.mesh if shape.kind == "convex" else None, shape.T_link_shape))
    children: dict[str, list] = {}
    for joint in urdf.joints:
        children.setdefault(joint.parent, []).append(joint)

    static_links = set()
    hand_motors, gears = hand_transmission(robot)
    followers = {gear.joints[0] for gear in gears}

    def add_link(parent: ET.Element, link: str, T_parent_link: np.ndarray, joint, fixed_to_world: bool) -> None:
        name = robot_body(link)
        body = ET.SubElement(parent, "body", name=name)
        _pose(body, T_parent_link)
        if joint is not None and joint.kind != "fixed":
            j = ET.SubElement(body, "joint", name=joint.name, type="slide" if joint.kind == "prismatic" else "hinge",
                              axis=_nums(joint.axis))
            # A follower's limits are its leader's through the gear (the hand spec keeps coupled
            # joints within their limits); a second, redundant pair of stiff constraints on the
            # same motion makes the solver's problem ill-posed (the distal link jumps when a
            # finger rests on its limit), so only leaders and uncoupled joints have limits.
            if joint.kind != "continuous" and joint.name not in followers:
                # limits as stiff as the motors: a motor holding a joint at its limit must not
                # bounce against it
                j.set("range", _nums([joint.lower, joint.upper]))
                j.set("solreflimit", writer.solref)
                j.set("solimplimit", _nums(MOTOR_SOLIMP))
        if fixed_to_world:
            static_links.add(link)
        d = dynamics[link]
        if d.mass > 0.0:
            R = d.T_link_inertial[:3, :3]
            ET.SubElement(body, "inertial", mass=_num(d.mass), pos=_nums(d.T_link_inertial[:3, 3]),
                          fullinertia=_full_inertia(R @ physical_inertia(d.inertia, link) @ R.T))
        for shape in shapes_of.get(link, []):
            writer.geom(body, name, shape)
        for child in children.get(link, []):
            add_link(body, child.child, child.T_parent_joint, child, fixed_to_world and child.kind == "fixed")

    add_link(writer.worldbody, urdf.root, np.asarray(robot.T_world_base, dtype=float), None, True)

    body = ET.SubElement(writer.worldbody, "body", name=TARGET_BODY)
    _pose(body, np.asarray(target.T_world_obj, dtype=float))
    ET.SubElement(body, "freejoint", name=TARGET_BODY)
    # uniform density: the mesh's inertia about its centre of mass, scaled to the object's mass
    inertia = np.asarray(target.mesh.moment_inertia, dtype=float) * (target.mass / target.mesh.mass)
    ET.SubElement(body, "inertial", mass=_num(target.mass), pos=_nums(target.center_of_mass),
                  fullinertia=_full_inertia(inertia))
    for shape in object_shapes(target):
        writer.geom(body, TARGET_BODY, shape)
    for obstacle in obstacles:
        name = obstacle_body(obstacle.name)
        body = ET.SubElement(writer.worldbody, "body", name=name)
        _pose(body, np.asarray(obstacle.T_world_obj, dtype=float))
        for shape in object_shapes(obstacle):
            writer.geom(body, name, shape)

    def robot_friction(link: str) -> tuple[float, float]:
        if link in hand_links:
            return HAND_FRICTION, HAND_FRICTION
        d = dynamics[link]
        return (PYBULLET_DEFAULT_FRICTION if d.lateral_friction is None else d.lateral_friction,
                0.0 if d.spinning_friction is None else d.spinning_friction)

    links = [link.name for link in urdf.links if writer.geoms.get(robot_body(link.name))]
    target_geoms = writer.geoms[TARGET_BODY]
    obstacle_geoms = [(o, writer.geoms[obstacle_body(o.name)]) for o in obstacles]
    penetration_pairs = []
    for link in links:
        lateral, spinning = robot_friction(link)
        for g1 in writer.geoms[robot_body(link)]:
            for g2 in target_geoms:
                writer.pair(g1, g2, lateral * target.friction, spinning * target.torsional_friction)
                penetration_pairs.append((g1, g2))
            for obstacle, geoms in obstacle_geoms:
                for g2 in geoms:
                    if link not in static_links:  # two static bodies never touch in the simulation
                        writer.pair(g1, g2, lateral * obstacle.friction, 0.0)
                    penetration_pairs.append((g1, g2))
    for obstacle, geoms in obstacle_geoms:
        for g1 in target_geoms:
            for g2 in geoms:
                writer.pair(g1, g2, target.friction * obstacle.friction, 0.0)
                penetration_pairs.append((g1, g2))
    hand_with_geoms = [link for link in links if link in hand_links]
    for i, a in enumerate(hand_with_geoms):
        for b in hand_with_geoms[i + 1:]:
            if frozenset((a, b)) in robot.adjacent_links:
                continue
            for g1 in writer.geoms[robot_body(a)]:
                for g2 in writer.geoms[robot_body(b)]:
                    writer.pair(g1, g2, HAND_FRICTION * HAND_FRICTION, HAND_FRICTION * HAND_FRICTION)
                    penetration_pairs.append((g1, g2))

    arm_joints = [robot.joint_names[i] for i in robot.arm_indices]
    effort = np.asarray(robot.effort_limits, dtype=float)[np.asarray(robot.arm_indices)]
    arm_motors = tuple(Motor(arm_motor(j), (j,), (1.0,), float(e), POSITION_GAIN) for j, e in zip(arm_joints, effort))
    for motor in (*arm_motors, *hand_motors, *gears):
        writer.motor(motor)
    text = ET.tostring(writer.root, encoding="unicode")
    return MjcfScene(text, tuple(penetration_pairs), arm_motors, hand_motors, gears)


def hand_transmission(robot) -> tuple[tuple[Motor, ...], tuple[Motor, ...]]:
    """(a motor per actuated coordinate, bounded by its effort limit; the gears tying each coupled
    joint to its actuator's leading joint, as BulletWorld's: q_follower = (c_f / c_lead) q_lead)."""
    hand = robot.hand
    coupling = np.asarray(hand.coupling, dtype=float)
    limits = actuator_effort_limits(robot)
    motors, gears = [], []
    for k, name in enumerate(hand.actuated_names):
        driven = np.flatnonzero(np.abs(coupling[:, k]) > TOL.zero)
        motors.append(Motor(hand_motor(name), tuple(hand.joint_names[j] for j in driven),
                            tuple(float(c) for c in coupling[driven, k]), float(limits[k]), POSITION_GAIN))
        lead = driven[np.argmax(np.abs(coupling[driven, k]))]
        for follower in driven[driven != lead]:
            ratio = float(coupling[follower, k] / coupling[lead, k])
            gears.append(Motor(gear_motor(hand.joint_names[follower]),
                               (hand.joint_names[follower], hand.joint_names[lead]), (1.0, -ratio),
                               GEAR_MAX_FORCE, GEAR_ERP))
    return tuple(motors), tuple(gears)
