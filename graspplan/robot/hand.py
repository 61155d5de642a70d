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
so a Barrett finger stops as a whole (no breakaway).
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import fcl
import numpy as np
import trimesh

from graspplan.errors import RobotError
from graspplan.robot.geometry import LinkShape, fcl_geometry, fcl_transform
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
        normal: (3,) world frame, unit, pointing into the object (the object mesh's face normal,
            flipped).
        link: the finger link that touches; finger: its finger.
    """

    position: np.ndarray
    normal: np.ndarray
    link: str
    finger: str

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
            False if it reached its joint limit (or its jaw partner touched first).
    """

    u: np.ndarray
    q_hand: np.ndarray
    contacts: tuple[HandContact, ...]
    finger_stopped_by_contact: tuple[bool, ...]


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
        T_palm_tcp: (4, 4) the grasp centre frame in the palm frame (z = approach direction).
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
        self.fingers = tuple(self._finger(f, k, spec_path) for k, f in enumerate(spec.fingers))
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
        for array in (self.u_lower, self.u_upper, self.coupling, self.T_palm_tcp):
            array.setflags(write=False)
        self._link_index = {n: i for i, n in enumerate(self.link_names)}
        self._shapes = tuple(s for s in robot.collision_shapes if s.link in self._link_index)
        self._fcl = tuple(fcl_geometry(s) for s in self._shapes)
        self._reach = self._reach_bounds(urdf)
        # (n_shapes, n_actuated): which actuators move each shape
        self._moved_by = (self._reach > 0).astype(float) @ (self.coupling != 0) > 0

    def _reach_bounds(self, urdf: UrdfRobot) -> np.ndarray:
        """(n_shapes, n_hand_joints): for each shape and each joint that moves it, a bound on the
        distance of the shape's points from the joint axis (m; 1 for a prismatic joint), so that
        sum_j reach[s, j] |dq_j| bounds the speed of the shape's points."""
        joints = {j.name: j for j in urdf.joints}
        reach = np.zeros((len(self._shapes), len(self.joint_names)))
        for row, shape in enumerate(self._shapes):
            # radius of the shape about its link's origin, then up the chain by the joint offsets
            span = np.linalg.norm(shape.T_link_shape[:3, 3]) + np.max(np.linalg.norm(shape.mesh.vertices, axis=1))
            i = self.link_names.index(shape.link)
            while self._tree.parent_joint[i] is not None:
                joint = joints[self._tree.parent_joint[i]]
                if joint.kind != "fixed":
                    reach[row, self.joint_names.index(joint.name)] = 1.0 if joint.kind == "prismatic" else span
                span += np.linalg.norm(joint.T_parent_joint[:3, 3])
                i = self._tree.parent_link[i]
        return reach

    def _finger(self, spec, k: int, spec_path: Path) -> Finger:
        field = f"hand.fingers[{k}]"
        for link in spec.links:
            if link not in self.link_names:
                raise RobotError(f"{link!r} is not a hand link; hand links: {', '.join(self.link_names)}",
                                 source=spec_path, field=f"{field}.links")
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

    # ---- closing ----------------------------------------------------------------------------------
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
                            T_world_obj: np.ndarray, *, max_steps: int = 200,
                            resolution: float = 1e-4) -> ClosingResult:
        """Close every finger from ``u_preshape`` until it touches ``obj_mesh`` (posed at T_world_obj,
        4x4) or reaches its limit. A link touches when its gap to the object is below ``resolution``
        (m). Fingers advance by conservative steps (gap / bound on the links' speed), so they never
        pass through a thin object; ``max_steps`` caps the steps per finger. Palm contacts are not
        reported."""
        from graspplan.robot.model import check_transform

        T_world_palm = check_transform(T_world_palm, "T_world_palm")
        T_world_obj = check_transform(T_world_obj, "T_world_obj")
        u0 = self.check_u(u_preshape, "u_preshape")
        if np.any(u0 < self.u_lower - 1e-9) or np.any(u0 > self.u_upper + 1e-9):
            raise RobotError("pre-shape outside the actuator limits", field="u_preshape")
        if max_steps < 1 or resolution <= 0:
            raise RobotError("max_steps must be >= 1 and resolution > 0", field="max_steps")
        obj = _fcl_mesh_object(obj_mesh, T_world_obj)
        u_final = u0.copy()
        stopped = [False] * len(self.fingers)
        contacts: list[HandContact] = []
        for group in self._finger_groups():
            shapes = [i for i, s in enumerate(self._shapes) if any(s.link in self.fingers[k].link_names for k in group)]
            u_end, touching = self._close_group(T_world_palm, u0, self.fingers[group[0]].closing_direction, shapes,
                                                obj, obj_mesh, T_world_obj, max_steps, resolution)
            u_final += u_end - u0  # groups move disjoint actuators
            for k in group:
                for link in self.fingers[k].link_names:
                    on_link = [touch for touch in touching if self._shapes[touch[0]].link == link]
                    if on_link:
                        stopped[k] = True
                        contacts.append(self._contact(min(on_link, key=lambda touch: touch[1]), obj_mesh,
                                                      T_world_obj, link, self.fingers[k].name))
        return ClosingResult(u_final, self.coupling @ u_final, tuple(contacts), tuple(stopped))

    def _close_group(self, T_world_palm, u0, direction, shapes, obj, obj_mesh, T_world_obj, max_steps, resolution):
        """Close one finger group from u0 (GraspIt!'s auto-grasp): advance along ``direction``; when
        links touch, stop the actuators that move them and go on with the others (the distal joints
        of a fully actuated finger keep curling), until nothing moves. Returns the final u and the
        touching shapes as (shape index, gap, object point (3,) world, approach (3,) world)."""
        u, touching = u0, []
        while True:
            u, touched = self._advance(T_world_palm, u, direction, shapes, obj, obj_mesh, T_world_obj,
                                       max_steps, resolution)
            touching += touched
            if not touched:
                return u, touching
            frozen = self._moved_by[[i for i, *_ in touched]].any(axis=0)
            direction = np.where(frozen, 0.0, direction)
            shapes = [i for i in shapes if np.any(self._moved_by[i] & (direction != 0))]
            if not shapes:
                return u, touching

    def _advance(self, T_world_palm, u0, direction, shapes, obj, obj_mesh, T_world_obj, max_steps, resolution):
        """Move u = u0 + t * direction from t = 0 until a shape's gap to the object is below
        ``resolution`` or t reaches the actuator limits. Returns u there and the touching shapes."""
        moving = direction != 0
        room = np.where(direction[moving] > 0, self.u_upper[moving] - u0[moving], self.u_lower[moving] - u0[moving])
        t_max = max(float(np.min(room / direction[moving])), 0.0)
        # Bound on how fast (m per unit t) any point of each shape moves along the closing motion;
        # shapes this motion does not move cannot come into contact.
        speed = self._reach[shapes] @ np.abs(self.coupling @ direction)
        shapes, speed = [i for i, v in zip(shapes, speed) if v > 0], speed[speed > 0]
        if not shapes:
            return u0, []
        objects = [fcl.CollisionObject(self._fcl[i], fcl.Transform()) for i in shapes]
        request = fcl.DistanceRequest(enable_nearest_points=True)
        # Lower bounds on each shape's gap: exact where fcl was asked, else the last exact gap less
        # the most the shape can have moved since. Only shapes that may decide the next step (or
        # may touch) are asked again, which saves most distance queries.
        bound = np.zeros(len(shapes))
        t = 0.0
        for _ in range(max_steps):
            poses = self.link_transforms(u0 + t * direction, T_world_palm)
            horizon = bound / speed
            ask = (bound <= resolution) | (horizon <= 2.0 * np.min(horizon))
            touching = []
            for k in np.flatnonzero(ask):
                i, o = shapes[k], objects[k]
                shape = self._shapes[i]
                T_world_link = poses[self._link_index[shape.link]]
                o.setTransform(fcl_transform(T_world_link @ shape.T_link_shape))
                result = fcl.DistanceResult()
                bound[k] = fcl.distance(o, obj, request, result)
                if bound[k] <= 0:  # overlapping (only possible at the pre-shape)
                    depth, p_object = _penetration_point(o, obj, shape, T_world_link)
                    touching.append((i, depth, p_object, np.zeros(3)))
                elif bound[k] <= resolution:
                    p_link, p_object = _nearest_points(result, shape, T_world_link, obj_mesh, T_world_obj)
                    touching.append((i, float(bound[k]), p_object, p_object - p_link))
            if touching:
                return u0 + t * direction, touching
            if t >= t_max:
                return u0 + t_max * direction, []
            step = min(float(np.min(bound / speed)), t_max - t)
            bound -= speed * step
            t += step
        log.debug("closing stopped after %d steps without contact (gap >= %.2g m)", max_steps, float(np.min(bound)))
        return u0 + t * direction, []

    def _contact(self, touch, obj_mesh, T_world_obj, link: str, finger: str) -> HandContact:
        """Contact of one link from (shape, gap, object point, approach): the point projected onto
        the mesh; the inward normal is the flipped normal of the nearest face (at an edge or a
        vertex, of the adjacent face that best faces the finger's approach)."""
        _, _, p_world, approach = touch
        R_world_obj, p_world_obj = T_world_obj[:3, :3], T_world_obj[:3, 3]
        p_obj = R_world_obj.T @ (p_world - p_world_obj)
        closest, _, triangle = trimesh.proximity.closest_point(obj_mesh, p_obj[None, :])
        inward = -_adjacent_face_normals(obj_mesh, closest[0], int(triangle[0]))
        n_obj = inward[np.argmax(inward @ (R_world_obj.T @ approach))]
        position = R_world_obj @ closest[0] + p_world_obj
        return HandContact(position, R_world_obj @ n_obj, link, finger)


def _nearest_points(result: fcl.DistanceResult, shape: LinkShape, T_world_link: np.ndarray,
                    obj_mesh: trimesh.Trimesh, T_world_obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points (link, object) closest to each other. fcl's sphere-vs-mesh distance returns its
    nearest points in the objects' local frames (and swapped), so for a sphere they are recomputed:
    the object point is the mesh point closest to the sphere's centre."""
    if shape.kind != "sphere":
        return tuple(np.asarray(p, dtype=float) for p in result.nearest_points)
    T_world_shape = T_world_link @ shape.T_link_shape
    centre = T_world_shape[:3, 3]
    R_world_obj, p_world_obj = T_world_obj[:3, :3], T_world_obj[:3, 3]
    closest, _, _ = trimesh.proximity.closest_point(obj_mesh, (R_world_obj.T @ (centre - p_world_obj))[None, :])
    p_object = R_world_obj @ closest[0] + p_world_obj
    towards = p_object - centre
    return centre + shape.params[0] * towards / np.linalg.norm(towards), p_object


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


def _adjacent_face_normals(mesh: trimesh.Trimesh, point: np.ndarray, triangle: int, tol: float = 1e-7) -> np.ndarray:
    """Outward normals (k, 3) of the faces within ``tol`` (m) of ``point``, a point on the surface;
    ``triangle`` (the closest face) comes first."""
    candidates = np.array([f for f in mesh.triangles_tree.intersection(np.r_[point - tol, point + tol])
                           if f != triangle], dtype=int)
    faces = [triangle]
    if len(candidates):
        on = trimesh.triangles.closest_point(mesh.triangles[candidates], np.repeat(point[None, :], len(candidates), 0))
        faces += list(candidates[np.linalg.norm(on - point, axis=1) <= tol])
    return mesh.face_normals[faces]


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
