"""Hand: actuated coordinates and couplings, pre-shapes, fingers, and close-until-contact.

A hand is driven by a few actuated coordinates u (the Barrett hand: spread + one flexion per finger;
the Panda gripper: one finger opening). Every hand joint follows one of them linearly:
``q_joint = ratio * u_actuator`` (a coupled distal joint has ratio k, a mimic joint ratio 1).

Closing (:meth:`Hand.close_until_contact`) is geometric, as GraspIt!'s auto-grasp and Simox's
closeActors: each finger moves along its closing direction in u from the pre-shape until one of its
links comes within ``resolution`` of the object. It advances by conservative steps: the fcl gap
divided by a bound on how fast the finger's points move, so it cannot pass through a thin object
and needs few steps (a dozen, typically). The contact is read from fcl's nearest points, projected
onto the object mesh (trimesh) for the point and the face normal. Fingers that share an actuator
(the two jaws of a parallel gripper) close together and stop when the first of them touches.
When a link touches, the actuators that move it stop and the finger's other closing actuators go
on (a fully actuated finger wraps its distal links around the object); coupled joints stay coupled,
so a Barrett finger stops as a whole (no breakaway). Obstacles (the table under the object, a bin
wall) stop a finger the same way, without a contact: no finger passes through them. The result
carries the closing motion itself (:attr:`ClosingResult.path`): all fingers start together and
move at one rate along their closing directions, each stopping where it stopped, so a timed
"close" segment through those waypoints sweeps exactly what was checked.
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass, field
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import fcl
import numpy as np
import trimesh
from numba import njit

from graspplan.errors import RobotError
from graspplan.geometry.surface import FEATURE_TOL_M, adjacent_face_normals
from graspplan.robot.geometry import LinkShape, fcl_geometry, fcl_transform, shape_object_points
from graspplan.robot.kinematics import KinematicTree
from graspplan.robot.spec import HandSpec
from graspplan.robot.urdf import UrdfRobot

if TYPE_CHECKING:
    from graspplan.grasp.contact import Contact
    from graspplan.robot.model import RobotModel

log = logging.getLogger(__name__)

REQUIRED_PRESHAPES = ("open", "wide", "pinch")


@dataclass(frozen=True, eq=False)
class Finger:
    """A finger: its links (subset of Hand.link_names) and the unit direction (n_actuated,) in u
    along which it closes."""

    name: str
    link_names: tuple[str, ...]
    closing_direction: np.ndarray


@dataclass(frozen=True, eq=False)
class HandContact:
    """A finger touching the object.

    Attributes:
        position: (3,) world frame, on the object surface (m).
        normal: (3,) world frame, unit, pointing into the object: the direction the link pushes
            (inside a face the face's normal, flipped; on an edge or a vertex from the link to it).
        link: the finger link that touches; finger: its finger.
        face_normals: (k, 3) world frame, unit, outward: the normals of the object's faces that meet
            at the contact (within ``FEATURE_TOL_M``; the nearest face first), the faces the normal
            was chosen from; what :func:`graspplan.geometry.surface.pushes_off_edge` judges the
            push by. Empty for a contact not found on a mesh (one made by hand).
    """

    position: np.ndarray
    normal: np.ndarray
    link: str
    finger: str
    face_normals: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def to_grasp_contact(self, model: str = "point_friction", friction: float = 0.5,
                         torsional_friction: float = 0.0) -> Contact:
        """The contact for grasp analysis (graspplan.grasp.Contact), with a contact model."""
        from graspplan.grasp.contact import Contact

        if model == "frictionless":
            friction = 0.0
        return Contact(position=self.position, normal=self.normal, model=model, friction=friction,
                       torsional_friction=torsional_friction)


@dataclass(frozen=True, eq=False)
class ClosingResult:
    """Outcome of closing the hand.

    Attributes:
        u: (n_actuated,) final actuated coordinates.
        q_hand: (len(robot.hand_indices),) final hand joint values (couplings applied).
        contacts: one HandContact per touching link.
        finger_stopped_by_contact: per finger (Hand.fingers order), True if it touches the object,
            False if it reached its joint limit, an obstacle, or its jaw partner touched first.
        path: (k, n_actuated) the closing motion, k >= 2: u from the pre-shape (first row) to ``u``
            (last row) through every point where some finger stopped or changed direction; straight
            between rows.
    """

    u: np.ndarray
    q_hand: np.ndarray
    contacts: tuple[HandContact, ...]
    finger_stopped_by_contact: tuple[bool, ...]
    path: np.ndarray


class Hand:
    """The hand of a RobotModel (``robot.hand``); see the module docstring.

    Attributes:
        name, palm_link: the hand's name and the link its fingers hang from.
        joint_names: the hand joints, in the order of ``q[robot.hand_indices]``.
        link_names: the palm and every link below it (rows of :meth:`link_transforms`).
        actuated_names, n_actuated, u_lower, u_upper: the actuated coordinates u and their limits.
        coupling: (len(joint_names), n_actuated) with q_hand = coupling @ u.
        fingers: the fingers, each with its links and closing direction in u.
        preshapes: name -> u (n_actuated,), at least "open", "wide" and "pinch".
        synergies: name -> a closing direction (n_actuated,) (eigengrasp); preshape_synergies:
            pre-shape name -> the synergy that hand closes along (see :meth:`closing_directions`).
        T_palm_tcp: (4, 4) the grasp centre frame in the palm frame (z = approach direction).
        reach_radius: bound [m] on the distance of any point of the hand's collision geometry from
            the palm origin, in any configuration.
    """

    def __init__(self, spec: HandSpec, spec_path: Path, urdf: UrdfRobot, robot: RobotModel, T_palm_tcp: np.ndarray):
        self.name = spec.name
        self.palm_link = spec.palm_link
        self.T_palm_tcp = T_palm_tcp
        self.joint_names = tuple(robot.joint_names[i] for i in robot.hand_indices)
        self._tree = KinematicTree(urdf, self.palm_link, self.joint_names)
        self.link_names = self._tree.link_names
        self.actuated_names = tuple(a.name for a in spec.actuators)
        self.n_actuated = len(self.actuated_names)
        self.u_lower = np.array([a.lower for a in spec.actuators], dtype=float)
        self.u_upper = np.array([a.upper for a in spec.actuators], dtype=float)
        if len(set(self.actuated_names)) != self.n_actuated:
            raise RobotError("duplicate actuator names", source=spec_path, field="hand.actuators")
        # coupling matrix: q_hand = E @ u
        self.coupling = np.zeros((len(self.joint_names), self.n_actuated))
        for k, actuator in enumerate(spec.actuators):
            field = f"hand.actuators[{k}]"
            if not actuator.lower < actuator.upper:
                raise RobotError(f"lower {actuator.lower} must be < upper {actuator.upper}", source=spec_path,
                                 field=field)
            for joint, ratio in actuator.joints.items():
                if joint not in self.joint_names:
                    raise RobotError(f"{joint!r} is not a hand joint; hand joints: {', '.join(self.joint_names)}",
                                     source=spec_path, field=f"{field}.joints")
                i = self.joint_names.index(joint)
                if np.any(self.coupling[i]):
                    raise RobotError(f"joint {joint!r} is driven by two actuators", source=spec_path,
                                     field=f"{field}.joints")
                self.coupling[i, k] = ratio
        undriven = [n for n, row in zip(self.joint_names, self.coupling) if not np.any(row)]
        if undriven:
            raise RobotError(f"hand joints driven by no actuator: {undriven}", source=spec_path,
                             field="hand.actuators")
        hand_lower, hand_upper = robot.lower[robot.hand_indices], robot.upper[robot.hand_indices]
        for u in (self.u_lower, self.u_upper):
            q = self.coupling @ u
            bad = (q < hand_lower - 1e-9) | (q > hand_upper + 1e-9)
            if np.any(bad):
                raise RobotError(f"actuator limits drive joints {[n for n, b in zip(self.joint_names, bad) if b]} "
                                 "outside their URDF limits", source=spec_path, field="hand.actuators")
        self.fingers = tuple(self._finger(f, k, spec_path, urdf) for k, f in enumerate(spec.fingers))
        self.preshapes = {}
        for name, values in spec.preshapes.items():
            u = np.array(values, dtype=float)
            if u.shape != (self.n_actuated,) or np.any(u < self.u_lower) or np.any(u > self.u_upper):
                raise RobotError(f"expected {self.n_actuated} values ({', '.join(self.actuated_names)}) within "
                                 f"[{self.u_lower.tolist()}, {self.u_upper.tolist()}], got {values}",
                                 source=spec_path, field=f"hand.preshapes.{name}")
            u.setflags(write=False)
            self.preshapes[name] = u
        missing = [n for n in REQUIRED_PRESHAPES if n not in self.preshapes]
        if missing:
            raise RobotError(f"missing pre-shapes {missing}", source=spec_path, field="hand.preshapes")
        self.synergies = {}
        for name, weights in spec.synergies.items():
            direction = np.zeros(self.n_actuated)
            for actuator, value in weights.items():
                if actuator not in self.actuated_names:
                    raise RobotError(f"unknown actuator {actuator!r}; actuators: {', '.join(self.actuated_names)}",
                                     source=spec_path, field=f"hand.synergies.{name}")
                direction[self.actuated_names.index(actuator)] = value
            if not any(np.any((direction != 0) & (f.closing_direction != 0)) for f in self.fingers):
                raise RobotError("closes no finger (no weight on any finger's closing actuators)", source=spec_path,
                                 field=f"hand.synergies.{name}")
            direction.setflags(write=False)
            self.synergies[name] = direction
        for preshape, synergy in spec.preshape_synergies.items():
            if preshape not in self.preshapes:
                raise RobotError(f"unknown pre-shape {preshape!r}; pre-shapes: {', '.join(self.preshapes)}",
                                 source=spec_path, field="hand.preshape_synergies")
            if synergy not in self.synergies:
                raise RobotError(f"unknown synergy {synergy!r}; synergies: {', '.join(self.synergies) or 'none'}",
                                 source=spec_path, field=f"hand.preshape_synergies.{preshape}")
        self.preshape_synergies = dict(spec.preshape_synergies)
        for array in (self.u_lower, self.u_upper, self.coupling, self.T_palm_tcp):
            array.setflags(write=False)
        self._link_index = {n: i for i, n in enumerate(self.link_names)}
        self._joint_column = {n: j for j, n in enumerate(self.joint_names)}
        self._shapes = tuple(s for s in robot.collision_shapes if s.link in self._link_index)
        self._fcl = tuple(fcl_geometry(s) for s in self._shapes)
        self._reach = self._reach_bounds(urdf)
        self.reach_radius = max(self._span_from_palm(urdf, s) for s in self._shapes) if self._shapes else 0.0
        # (n_shapes, n_actuated): which actuators move each shape
        self._moved_by = (self._reach > 0).astype(float) @ (self.coupling != 0) > 0
        # bounding sphere of each shape in its link frame (centre (n, 4) homogeneous, radius (n,))
        centroids = [s.mesh.vertices.mean(axis=0) for s in self._shapes]
        self._sphere_centre = np.array([s.T_link_shape @ np.r_[c, 1.0] for s, c in zip(self._shapes, centroids)]
                                       ).reshape(-1, 4)
        self._sphere_radius = np.array([np.max(np.linalg.norm(s.mesh.vertices - c, axis=1))
                                        for s, c in zip(self._shapes, centroids)])
        self._shape_link_row = np.array([self._link_index[s.link] for s in self._shapes], dtype=int)
        # shape pairs that closing keeps apart: different links, not joined by a joint
        self._self_pairs = np.array([(a, b) for a in range(len(self._shapes)) for b in range(a + 1, len(self._shapes))
                                     if self._shapes[a].link != self._shapes[b].link
                                     and frozenset((self._shapes[a].link, self._shapes[b].link))
                                     not in robot.adjacent_links], dtype=int).reshape(-1, 2)

    def _reach_bounds(self, urdf: UrdfRobot) -> np.ndarray:
        """(n_shapes, n_hand_joints): for each shape and each joint that moves it, a bound on the
        distance of the shape's points from the joint axis (m; 1 for a prismatic joint), so that
        sum_j reach[s, j] |dq_j| bounds the speed of the shape's points."""
        reach = np.zeros((len(self._shapes), len(self.joint_names)))
        for row, shape in enumerate(self._shapes):
            for joint, span in self._chain_spans(urdf, shape):
                if joint is not None and joint.kind != "fixed":
                    reach[row, self.joint_names.index(joint.name)] = 1.0 if joint.kind == "prismatic" else span
        return reach

    def _chain_spans(self, urdf: UrdfRobot, shape: LinkShape) -> list:
        """(joint, bound on the distance of the shape's points from that joint's origin [m]) for
        each joint from the shape's link up to the palm: the shape's radius about its link origin,
        plus the joint offsets passed on the way (a prismatic joint's travel is not counted)."""
        joints = {j.name: j for j in urdf.joints}
        span = np.linalg.norm(shape.T_link_shape[:3, 3]) + np.max(np.linalg.norm(shape.mesh.vertices, axis=1))
        out = []
        i = self.link_names.index(shape.link)
        while self._tree.parent_joint[i] is not None:
            joint = joints[self._tree.parent_joint[i]]
            out.append((joint, span))
            span += np.linalg.norm(joint.T_parent_joint[:3, 3])
            i = self._tree.parent_link[i]
        out.append((None, span))
        return out

    def _span_from_palm(self, urdf: UrdfRobot, shape: LinkShape) -> float:
        """Bound [m] on the distance of the shape's points from the palm origin (any u), plus the
        travel of the prismatic joints moving it."""
        spans = self._chain_spans(urdf, shape)
        travel = sum(max(abs(j.lower), abs(j.upper)) for j, _ in spans if j is not None and j.kind == "prismatic")
        return float(spans[-1][1] + travel)

    def _finger(self, spec, k: int, spec_path: Path, urdf: UrdfRobot) -> Finger:
        field = f"hand.fingers[{k}]"
        for link in spec.links:
            if link not in self.link_names:
                raise RobotError(f"{link!r} is not a hand link; hand links: {', '.join(self.link_names)}",
                                 source=spec_path, field=f"{field}.links")
        if not any(urdf.link(link).collisions for link in spec.links):  # one link without: robot check reports it
            raise RobotError(f"none of the links {', '.join(spec.links)} has <collision> geometry in {urdf.path}; a "
                             "finger needs some to touch anything", source=spec_path, field=f"{field}.links")
        direction = np.zeros(self.n_actuated)
        for name, value in spec.closing.items():
            if name not in self.actuated_names:
                raise RobotError(f"unknown actuator {name!r}; actuators: {', '.join(self.actuated_names)}",
                                 source=spec_path, field=f"{field}.closing")
            direction[self.actuated_names.index(name)] = value
        if np.linalg.norm(direction) == 0:
            raise RobotError("closing direction is zero", source=spec_path, field=f"{field}.closing")
        direction /= np.linalg.norm(direction)
        direction.setflags(write=False)
        return Finger(spec.name, tuple(spec.links), direction)

    # ---- coordinates ------------------------------------------------------------------------------
    def check_u(self, u: np.ndarray, field: str = "u") -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_actuated,) or not np.all(np.isfinite(u)):
            raise RobotError(f"expected {self.n_actuated} finite values ({', '.join(self.actuated_names)}), "
                             f"got shape {u.shape}", field=field)
        return u

    def expand(self, u: np.ndarray) -> np.ndarray:
        """Hand joint values (len(robot.hand_indices),) of actuated coordinates u (n_actuated,)."""
        return self.coupling @ self.check_u(u)

    def contract(self, q_hand: np.ndarray) -> np.ndarray:
        """Least-squares actuated coordinates (n_actuated,) of hand joint values (inverse of expand)."""
        return np.linalg.lstsq(self.coupling, np.asarray(q_hand, dtype=float), rcond=None)[0]

    def link_transforms(self, u: np.ndarray, T_world_palm: np.ndarray) -> np.ndarray:
        """T_world_link (len(link_names), 4, 4) of the hand floating at T_world_palm (no arm)."""
        return self._tree.link_transforms(self.expand(u), np.asarray(T_world_palm, dtype=float))

    def link_transforms_batch(self, U: np.ndarray, T_world_palm: np.ndarray) -> np.ndarray:
        """U (m, n_actuated), T_world_palm (4, 4) or (m, 4, 4) -> (m, len(link_names), 4, 4)."""
        U = np.asarray(U, dtype=float)
        return self._tree.link_transforms_batch(U @ self.coupling.T, np.asarray(T_world_palm, dtype=float))

    def point_jacobian(self, u: np.ndarray, T_world_palm: np.ndarray, link: str, p_world: np.ndarray) -> np.ndarray:
        """(6, len(joint_names)) Jacobian of a point p_world (3,) fixed to ``link``, the palm held at
        T_world_palm (4, 4): rows [v (m per rad or m); w (rad per rad)] in the world frame, columns
        the hand joints. A force f (3,) and moment m (3,) the link applies there need the joint
        efforts J^T [f; m]; per actuated coordinate, coupling^T J^T [f; m]."""
        tree = self._tree
        if link not in self._link_index:
            raise RobotError(f"{link!r} is not a hand link; hand links: {', '.join(self.link_names)}", field="link")
        p_world = np.asarray(p_world, dtype=float)
        frames = tree.frames(self.expand(u), np.asarray(T_world_palm, dtype=float))
        J = np.zeros((6, len(self.joint_names)))
        i = self._link_index[link]
        while tree.parent_joint[i] is not None:
            name = tree.parent_joint[i]
            if name in self._joint_column:
                j = self._joint_column[name]
                F = frames[tree.joint_frame[j]]  # z axis: the joint axis; origin on it
                if tree.joint_revolute[j]:
                    J[:3, j] = np.cross(F[:3, 2], p_world - F[:3, 3])
                    J[3:, j] = F[:3, 2]
                else:
                    J[:3, j] = F[:3, 2]
            i = tree.parent_link[i]
        return J

    def moved_links(self, k: int) -> frozenset[str]:
        """The links (with collision geometry) actuator k moves."""
        return frozenset(shape.link for shape, moved in zip(self._shapes, self._moved_by[:, k]) if moved)

    # ---- closing ----------------------------------------------------------------------------------
    def closing_directions(self, synergy: str | None = None) -> tuple[np.ndarray, ...]:
        """Each finger's closing direction (n_actuated,): its own (``synergy`` None), or the named
        synergy's components on the finger's own closing actuators, normalised (zeros: the synergy
        leaves the finger out and it does not move)."""
        if synergy is None:
            return tuple(f.closing_direction for f in self.fingers)
        if synergy not in self.synergies:
            raise RobotError(f"unknown synergy {synergy!r}; synergies: {', '.join(self.synergies) or 'none'}",
                             field="synergy")
        out = []
        for finger in self.fingers:
            d = np.where(finger.closing_direction != 0, self.synergies[synergy], 0.0)
            norm = np.linalg.norm(d)
            out.append(d / norm if norm > 0 else d)
        return tuple(out)

    def _finger_groups(self) -> list[list[int]]:
        """Fingers that share an actuator in their closing direction close together."""
        groups: list[list[int]] = []
        for k, finger in enumerate(self.fingers):
            support = finger.closing_direction != 0
            for group in groups:
                if np.any(self.fingers[group[0]].closing_direction[support] != 0):
                    group.append(k)
                    break
            else:
                groups.append([k])
        return groups

    def close_until_contact(self, T_world_palm: np.ndarray, u_preshape: np.ndarray, obj_mesh: trimesh.Trimesh,
                            T_world_obj: np.ndarray, *, obstacles: Sequence[fcl.CollisionObject] = (),
                            obstacle_bounds: np.ndarray | None = None, synergy: str | None = None,
                            max_steps: int = 200, resolution: float = 1e-4, clearance: float = 1e-3) -> ClosingResult:
        """Close every finger from ``u_preshape`` until it touches ``obj_mesh`` (posed at T_world_obj,
        4x4) or reaches its limit. A link touches when its gap to the object is below ``resolution``
        (m). ``obstacles``: fcl collision objects placed in the world frame (the table, a wall); a
        link that comes within ``clearance`` (m) of one, or of another finger or the palm, stops
        like a touching link, without a contact; ``obstacle_bounds`` (len(obstacles), 2, 3), their
        world bounding boxes (lower, upper corners), if given, spare distance queries to obstacles
        far from a link. All fingers close at once; they advance by
        conservative steps (gap / bound on the links' speed), so they never pass through a thin
        object; ``max_steps`` times the number of fingers caps the steps. ``synergy``: close along that
        synergy (:meth:`closing_directions`) instead of the fingers' own directions. Palm contacts
        are not reported."""
        from graspplan.robot.model import check_transform

        T_world_palm = check_transform(T_world_palm, "T_world_palm")
        T_world_obj = check_transform(T_world_obj, "T_world_obj")
        u0 = self.check_u(u_preshape, "u_preshape")
        if np.any(u0 < self.u_lower - 1e-9) or np.any(u0 > self.u_upper + 1e-9):
            raise RobotError("pre-shape outside the actuator limits", field="u_preshape")
        if max_steps < 1 or resolution <= 0 or clearance < resolution:
            raise RobotError("max_steps must be >= 1, resolution > 0 and clearance >= resolution", field="max_steps")
        scene = _ClosingScene(self, T_world_palm, u0, obj_mesh, T_world_obj, tuple(obstacles), obstacle_bounds,
                              resolution, clearance)
        # groups move disjoint actuators: one direction closes them all at one rate
        directions = self.closing_directions(synergy)
        direction = np.sum([directions[group[0]] for group in self._finger_groups()], axis=0)
        closing = direction.copy()
        u_final, touching, stages = u0, [], []
        t_total, budget = 0.0, max_steps * len(self.fingers)
        while budget > 0:
            t, touched, blocked, steps = self._advance(scene, u_final, direction, budget)
            budget -= steps
            if t > 0.0:
                stages.append((t_total, t_total + t, direction))
                t_total += t
                u_final = u_final + t * direction
            touching += touched
            stopping = [i for i, *_ in touched] + blocked
            if not stopping:
                if budget <= 0:
                    log.debug("closing stopped after %d steps without contact", max_steps * len(self.fingers))
                break
            # the actuators moving a stopped link stop; the finger's others go on (GraspIt!'s auto-grasp)
            direction = np.where(self._moved_by[stopping].any(axis=0), 0.0, direction)
            if not np.any(direction):
                break
        stopped = [False] * len(self.fingers)
        contacts: list[HandContact] = []
        if touching:  # each link's motion as the hand closes, for contacts without a push direction
            T_world_link = self.link_transforms(u_final, T_world_palm)
            T_world_link_on = self.link_transforms(u_final + 1e-4 * closing, T_world_palm)
        for k, finger in enumerate(self.fingers):
            for link in finger.link_names:
                on_link = [touch for touch in touching if self._shapes[touch[0]].link == link]
                if on_link:
                    stopped[k] = True
                    touch = min(on_link, key=lambda touch: touch[1])
                    row = self.link_names.index(link)
                    p_on = T_world_link_on[row] @ np.linalg.solve(T_world_link[row], np.r_[touch[2], 1.0])
                    contacts.append(self._contact(touch, p_on[:3] - touch[2], obj_mesh, T_world_obj, link,
                                                  finger.name))
        return ClosingResult(u_final, self.coupling @ u_final, tuple(contacts), tuple(stopped),
                             _closing_path(u0, stages, u_final))

    def _advance(self, scene: _ClosingScene, u0: np.ndarray, direction: np.ndarray, max_steps: int):
        """Move u = u0 + t * direction from t = 0 until a finger shape comes within the resolution
        of the object, an obstacle, another finger or the palm, t reaches the actuator limits, or
        ``max_steps`` steps are taken. Returns t there, the shapes touching the object as
        :meth:`_ClosingScene.object_touch` gives them, the shapes stopped by anything else
        (indices) and the steps taken."""
        moving = direction != 0
        room = np.where(direction[moving] > 0, self.u_upper[moving] - u0[moving], self.u_lower[moving] - u0[moving])
        t_max = max(float(np.min(room / direction[moving])), 0.0)
        # Bound on how fast (m per unit t) any point of each shape moves along the closing motion;
        # shapes this motion does not move cannot come into contact (except with a moving one).
        speed = self._reach @ np.abs(self.coupling @ direction)
        shapes = np.flatnonzero(speed > 0)
        if len(shapes) == 0:
            return 0.0, [], [], 0
        pairs = scene.pairs[(speed[scene.pairs[:, 0]] > 0) | (speed[scene.pairs[:, 1]] > 0)]
        pair_speed = speed[pairs[:, 0]] + speed[pairs[:, 1]]
        # Lower bounds on the gaps (shape-object, shape-obstacle, shape-shape): exact where fcl was
        # asked, else the last exact gap less the most the pair can have closed since. Only gaps
        # that may decide the next step (or may touch) are asked again, which saves most queries
        # (an obstacle far from the fingers is asked once).
        # A shape stops within ``resolution`` of the object (touching) and within ``clearance`` of
        # an obstacle or another hand shape (columns of ``stop``).
        stop = np.r_[scene.resolution, np.full(len(scene.obstacles), scene.clearance)]
        bound = np.zeros((len(shapes), 1 + len(scene.obstacles)))
        pair_bound = np.zeros(len(pairs))
        # constant over the steps (the loop below runs a few dozen times per closing: the bounds'
        # arithmetic is compiled, :func:`_update_bounds`, and the loop asks numpy for little else)
        shape_speed = np.ascontiguousarray(speed[shapes])
        shape_list, pair_list = shapes.tolist(), pairs.tolist()
        obstacles, clearance = len(scene.obstacles) > 0, scene.clearance
        unbounded = obstacles and not np.isfinite(scene.obstacle_bounds).any()
        shape_radius = self._sphere_radius[shapes][:, None]
        pair_a, pair_b = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
        radius_a, radius_b = self._sphere_radius[pair_a], self._sphere_radius[pair_b]
        ask = np.zeros(bound.shape, dtype=bool)
        ask_pairs = np.zeros(len(pairs), dtype=bool)
        t = 0.0
        for steps in range(1, max_steps + 1):
            scene.place(u0 + t * direction)
            if obstacles and not unbounded:
                bound[:, 1:] = np.maximum(bound[:, 1:], scene.box_gaps(shapes, shape_radius))
            nearest = _update_bounds(scene.centres, pair_a, pair_b, radius_a, radius_b, pair_speed, pair_bound,
                                     shape_speed, bound, stop, clearance, unbounded, ask, ask_pairs)
            touching, blocked = [], set()
            for k in ask.any(axis=1).nonzero()[0].tolist():
                i = shape_list[k]
                if obstacles:
                    for j in ask[k, 1:].nonzero()[0].tolist():
                        bound[k, 1 + j] = scene.obstacle_distance(i, j)
                    if (bound[k, 1:] <= clearance).any():
                        blocked.add(i)
                if ask[k, 0]:
                    bound[k, 0], touch = scene.object_touch(i)
                    if touch is not None:
                        touching.append(touch)
            for m in ask_pairs.nonzero()[0].tolist():
                a, b = pair_list[m]
                pair_bound[m] = scene.pair_distance(a, b)
                if pair_bound[m] <= clearance:
                    blocked.update(i for i in (a, b) if speed[i] > 0)
            if touching or blocked:
                return t, touching, sorted(blocked), steps
            if t >= t_max:
                return t_max, [], [], steps
            step = min(nearest, t_max - t)  # no gap can close in it
            bound -= shape_speed[:, None] * step
            pair_bound -= pair_speed * step
            t += step
        return t, [], [], max_steps

    def _contact(self, touch, motion: np.ndarray, obj_mesh, T_world_obj, link: str, finger: str) -> HandContact:
        """Contact of one link from (shape, gap, object point, push) and the link's motion (3,)
        world there as the hand closes: the point projected onto the mesh. Its inward normal
        inside a face is the face's; on an edge or a vertex it is the push, the direction from the
        link's nearest point to the object's (a sphere on a rim pushes down into the rim as well as
        across it), or, for a link too close for that direction or overlapping, the normal of the
        face meeting there that best faces the link's motion."""
        _, _, p_world, push = touch
        R_world_obj, p_world_obj = T_world_obj[:3, :3], T_world_obj[:3, 3]
        p_obj = R_world_obj.T @ (p_world - p_world_obj)
        closest, _, triangle = trimesh.proximity.closest_point(obj_mesh, p_obj[None, :])
        outward = adjacent_face_normals(obj_mesh, closest[0], int(triangle[0]), FEATURE_TOL_M)
        inward = -outward
        if len(inward) > 1 and np.any(push):
            n_obj = R_world_obj.T @ push
        else:
            n_obj = inward[np.argmax(inward @ (R_world_obj.T @ motion))]
        position = R_world_obj @ closest[0] + p_world_obj
        return HandContact(position, R_world_obj @ n_obj, link, finger, outward @ R_world_obj.T)


@njit(cache=True)
def _update_bounds(centres, pair_a, pair_b, radius_a, radius_b, pair_speed, pair_bound, shape_speed, bound, stop,
                   clearance, unbounded, ask, ask_pairs):
    """One closing step's bounds (see :meth:`Hand._advance`), in place: each pair's gap bound
    raised to its bounding spheres' gap (centres (n_shapes, 3) world [m], pairs of shapes pair_a,
    pair_b (m,), their radii (m,) [m]); with ``unbounded`` obstacles (no bounding boxes) the
    obstacle columns of ``bound`` (k, 1 + n_obstacles) raised to 0; then which gaps to ask fcl
    about (``ask`` (k, 1 + n_obstacles), ``ask_pairs`` (m,)): those within their ``stop`` (k,) or
    ``clearance`` [m], or whose horizon (bound / speed) is within twice the nearest. Returns the
    nearest horizon (unit t).

    Element by element what numpy's np.maximum, np.linalg.norm (its sum: x0^2 + x1^2, + x2^2),
    the divisions and np.min compute, to the bit."""
    nearest = np.inf
    for k in range(bound.shape[0]):
        for j in range(bound.shape[1]):
            if unbounded and j > 0 and not (bound[k, j] >= 0.0 or np.isnan(bound[k, j])):
                bound[k, j] = 0.0
            h = bound[k, j] / shape_speed[k]
            if h < nearest:
                nearest = h
    pair_nearest = np.inf
    for m in range(pair_a.shape[0]):
        a, b = pair_a[m], pair_b[m]
        d0, d1, d2 = centres[a, 0] - centres[b, 0], centres[a, 1] - centres[b, 1], centres[a, 2] - centres[b, 2]
        gap = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - radius_a[m] - radius_b[m]
        if not (pair_bound[m] >= gap or np.isnan(pair_bound[m])):
            pair_bound[m] = gap
        h = pair_bound[m] / pair_speed[m]
        if h < pair_nearest:
            pair_nearest = h
    nearest = min(nearest, pair_nearest)
    for k in range(bound.shape[0]):
        for j in range(bound.shape[1]):
            ask[k, j] = bound[k, j] <= stop[j] or bound[k, j] / shape_speed[k] <= 2.0 * nearest
    for m in range(pair_a.shape[0]):
        ask_pairs[m] = pair_bound[m] <= clearance or pair_bound[m] / pair_speed[m] <= 2.0 * nearest
    return nearest


_DIRECTION_GAP_M = 1e-5  # ten times fcl's distance accuracy: nearest points closer give no direction


class _ClosingScene:
    """What closing tests against, posed for one palm pose: the hand's shapes (placed per u), the
    object, the obstacles, and the pairs of hand shapes that must not meet (links of different
    bodies not joined by a joint, apart at the pre-shape)."""

    def __init__(self, hand: Hand, T_world_palm: np.ndarray, u0: np.ndarray, obj_mesh: trimesh.Trimesh,
                 T_world_obj: np.ndarray, obstacles: tuple, obstacle_bounds: np.ndarray | None, resolution: float,
                 clearance: float):
        self.hand, self.T_world_palm = hand, T_world_palm
        self.resolution, self.clearance = resolution, clearance
        if obstacle_bounds is None:
            obstacle_bounds = np.tile([[-np.inf], [np.inf]], (len(obstacles), 1, 3))
        self.obstacle_bounds = np.asarray(obstacle_bounds, dtype=float).reshape(len(obstacles), 2, 3)
        self._bounds_lower, self._bounds_upper = self.obstacle_bounds[None, :, 0], self.obstacle_bounds[None, :, 1]
        self.obj_mesh, self.T_world_obj = obj_mesh, T_world_obj
        self.obj = _fcl_mesh_object(obj_mesh, T_world_obj)
        self.obstacles = obstacles
        self.objects = [fcl.CollisionObject(g, fcl.Transform()) for g in hand._fcl]
        self._request = fcl.DistanceRequest(enable_nearest_points=True)
        self._plain = fcl.DistanceRequest()
        self._link_transforms = hand._tree.link_transforms_at(T_world_palm)
        self._T_link_shape = np.array([s.T_link_shape for s in hand._shapes], dtype=float).reshape(-1, 4, 4)
        self.place(u0)
        pairs = hand._self_pairs
        radius = hand._sphere_radius
        near = self.sphere_gaps(pairs[:, 0], pairs[:, 1], radius[pairs[:, 0]], radius[pairs[:, 1]]) <= clearance
        apart = np.ones(len(pairs), dtype=bool)
        apart[near] = [self.pair_distance(a, b) > clearance for a, b in pairs[near]]
        self.pairs = pairs[apart]

    def place(self, u: np.ndarray) -> None:
        """Pose the hand at coordinates u: link poses and bounding spheres now, each shape's fcl
        object when it is first asked about (most shapes are not asked at most steps)."""
        T_world_link = self._link_transforms(self.hand.coupling @ u)  # the poses Hand.link_transforms gives
        self._poses = T_world_link
        self._placed = [False] * len(self.objects)
        rows = self.hand._shape_link_row
        self.centres = np.einsum("nij,nj->ni", T_world_link[rows, :3], self.hand._sphere_centre)
        self._shape_poses = T_world_link[rows] @ self._T_link_shape  # each shape's link pose @ its offset

    def _object(self, i: int) -> fcl.CollisionObject:
        """Shape i's fcl object, posed at the last :meth:`place`."""
        o = self.objects[i]
        if not self._placed[i]:
            T_world_shape = self._shape_poses[i]
            o.setRotation(T_world_shape[:3, :3])  # as setTransform(fcl_transform(.)), without building a Transform
            o.setTranslation(T_world_shape[:3, 3])
            self._placed[i] = True
        return o

    def box_gaps(self, shapes: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Lower bounds (k, n_obstacles) [m] on the gaps of shapes (k,) to the obstacles, from their
        bounding spheres (radius (k, 1) [m]) and the obstacles' bounding boxes."""
        c = self.centres[shapes][:, None, :]
        d = c - np.minimum(np.maximum(c, self._bounds_lower), self._bounds_upper)  # np.clip's
        return np.maximum(np.sqrt(np.add.reduce(d * d, axis=2)) - radius, 0.0)  # np.linalg.norm's sum

    def sphere_gaps(self, a: np.ndarray, b: np.ndarray, radius_a: np.ndarray, radius_b: np.ndarray) -> np.ndarray:
        """Lower bounds (m,) [m] on the gaps of shape pairs (shapes a (m,) and b (m,), their bounding
        spheres' radii radius_a, radius_b (m,) [m]) from their bounding spheres."""
        if not len(a):
            return np.zeros(0)
        d = self.centres[a] - self.centres[b]
        return np.sqrt(np.add.reduce(d * d, axis=1)) - radius_a - radius_b  # np.linalg.norm's sum

    def obstacle_distance(self, i: int, j: int) -> float:
        return fcl.distance(self._object(i), self.obstacles[j], self._plain, fcl.DistanceResult())

    def pair_distance(self, a: int, b: int) -> float:
        return fcl.distance(self._object(a), self._object(b), self._plain, fcl.DistanceResult())

    def object_touch(self, i: int):
        """(gap [m], the touch (shape, gap, object point, push) or None) of shape i; push: the unit
        direction (world) from the link's nearest point to the object's, zeros when the link
        overlaps the object or is closer than ``_DIRECTION_GAP_M`` (the points then give none)."""
        shape, o = self.hand._shapes[i], self._object(i)
        T_world_link = self._poses[self.hand._shape_link_row[i]]
        result = fcl.DistanceResult()
        gap = fcl.distance(o, self.obj, self._request, result)
        if gap <= 0:  # overlapping (only possible at the pre-shape)
            depth, p_object = _penetration_point(o, self.obj, shape, T_world_link)
            return gap, (i, depth, p_object, np.zeros(3))
        if gap <= self.resolution:
            p_link, p_object = shape_object_points(o, self.obj, result, gap)
            push = (p_object - p_link) / gap if gap > _DIRECTION_GAP_M else np.zeros(3)
            return gap, (i, float(gap), p_object, push)
        return gap, None


def _closing_path(u0: np.ndarray, stages: list[tuple[float, float, np.ndarray]], u_final: np.ndarray) -> np.ndarray:
    """(k, n_actuated) the closing motion of all finger groups started together at one rate: u at
    t = 0 and at every stage boundary of any group, each group's stages summed (they move disjoint
    actuators); the last row is ``u_final``."""
    times = sorted({0.0, *(t for stage in stages for t in stage[:2])})
    path = [u0 + sum((d * np.clip(t - t0, 0.0, t1 - t0) for t0, t1, d in stages), np.zeros_like(u0)) for t in times]
    path = np.array(path if len(path) > 1 else [u0, u0], dtype=float)
    path[-1] = u_final
    return path


def _penetration_point(link_obj: fcl.CollisionObject, obj: fcl.CollisionObject, shape: LinkShape,
                       T_world_link: np.ndarray) -> tuple[float, np.ndarray]:
    """(-depth, world point) for a link overlapping the object: fcl's deepest contact, or, when fcl
    reports none (touching within its tolerance), the centre of the link shape."""
    collision = fcl.CollisionResult()
    fcl.collide(link_obj, obj, fcl.CollisionRequest(num_max_contacts=16, enable_contact=True), collision)
    if collision.contacts:
        deepest = max(collision.contacts, key=lambda c: c.penetration_depth)
        return -float(deepest.penetration_depth), np.asarray(deepest.pos, dtype=float)
    T_world_shape = T_world_link @ shape.T_link_shape
    return 0.0, T_world_shape[:3, :3] @ shape.mesh.centroid + T_world_shape[:3, 3]


_BVH_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _fcl_mesh_object(mesh: trimesh.Trimesh, T_world_obj: np.ndarray) -> fcl.CollisionObject:
    """An fcl BVH mesh of ``mesh`` at T_world_obj. The BVH is built once per mesh (kept while the
    mesh lives, rebuilt if its data changes: trimesh's hash follows its vertices and faces)."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise RobotError("expected a non-empty trimesh.Trimesh", field="obj_mesh")
    key = hash(mesh)
    cached = _BVH_CACHE.get(mesh)
    if cached is None or cached[0] != key:
        model = fcl.BVHModel()
        model.beginModel(len(mesh.vertices), len(mesh.faces))
        model.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64))
        model.endModel()
        cached = (key, model)
        _BVH_CACHE[mesh] = cached
    return fcl.CollisionObject(cached[1], fcl_transform(T_world_obj))
