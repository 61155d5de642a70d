"""Hand: actuated coordinates and couplings, pre-shapes, fingers, and close-until-contact.

A hand is driven by a few actuated coordinates u (the Barrett hand: spread + one flexion per finger;
the Panda gripper: one finger opening). Every hand joint follows one of them linearly:
``q_joint = ratio * u_actuator`` (a coupled distal joint has ratio k, a mimic joint ratio 1).

Closing (:meth:`Hand.close_until_contact`) is geometric, as GraspIt!'s auto-grasp and Simox's
closeActors: each finger moves along its closing direction in u from the pre-shape in coarse steps
until one of its links collides with the object (fcl), the step is refined by bisection until the
links move less than ``resolution``, and the contact is read from fcl's nearest points at the last
free configuration, projected onto the object mesh (trimesh) for the point and the face normal.
Fingers that share an actuator (the two jaws of a parallel gripper) close together and stop when
the first of them touches.
"""

from __future__ import annotations

import logging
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


@dataclass(frozen=True)
class Finger:
    """A finger: its links (subset of Hand.link_names) and the unit direction (n_actuated,) in u
    along which it closes."""

    name: str
    link_names: tuple[str, ...]
    closing_direction: np.ndarray


@dataclass(frozen=True)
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


@dataclass(frozen=True)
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
    """The hand of a RobotModel (``robot.hand``); see the module docstring."""

    def __init__(self, spec: HandSpec, spec_path: Path, urdf: UrdfRobot, robot: RobotModel):
        self.name = spec.name
        self.palm_link = spec.palm_link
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
        tcp_index, T_link_tcp = robot._tool("tcp")
        palm_index = robot.link_index(self.palm_link)
        if robot._tree.link_frame[tcp_index] != robot._tree.link_frame[palm_index]:
            raise RobotError("the tcp frame must be rigidly attached to the palm", source=spec_path,
                             field="tool_frames.tcp.link")
        offsets = robot._tree.link_offset
        self.T_palm_tcp = np.linalg.inv(offsets[palm_index]) @ offsets[tcp_index] @ T_link_tcp
        for array in (self.u_lower, self.u_upper, self.coupling, self.T_palm_tcp):
            array.setflags(write=False)
        self._link_index = {n: i for i, n in enumerate(self.link_names)}
        self._shapes = tuple(s for s in robot.collision_shapes if s.link in self._link_index)
        self._fcl = {id(s): fcl_geometry(s) for s in self._shapes}
        # Corners of each shape's bounding box, to measure how far a link moves between two poses.
        self._probe = {id(s): s.mesh.bounding_box.vertices for s in self._shapes}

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
                            T_world_obj: np.ndarray, *, max_steps: int = 100,
                            resolution: float = 1e-4) -> ClosingResult:
        """Close every finger from ``u_preshape`` until it touches ``obj_mesh`` (posed at T_world_obj,
        4x4) or reaches its limit. ``max_steps`` coarse steps span a finger's full range (an object
        thinner than one step can be missed); ``resolution`` (m) is how far the links may still move
        when the bisection stops. Palm contacts are not reported."""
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
            direction = self.fingers[group[0]].closing_direction
            shapes = [s for s in self._shapes if any(s.link in self.fingers[k].link_names for k in group)]
            t, touching = self._close_group(T_world_palm, u0, direction, shapes, obj, max_steps, resolution)
            u_final = u_final + t * direction
            if not touching:
                continue
            poses = self.link_transforms(u0 + t * direction, T_world_palm)
            for k in group:
                for link in self.fingers[k].link_names:
                    link_shapes = [s for s in touching if s.link == link]
                    if link_shapes:
                        stopped[k] = True
                        contacts.append(self._contact(link_shapes, poses, obj, obj_mesh, T_world_obj,
                                                      self.fingers[k].name))
        return ClosingResult(u_final, self.coupling @ u_final, tuple(contacts), tuple(stopped))

    def _collision_objects(self, shapes: list[LinkShape], poses: np.ndarray) -> list[fcl.CollisionObject]:
        return [fcl.CollisionObject(self._fcl[id(s)], fcl_transform(poses[self._link_index[s.link]] @ s.T_link_shape))
                for s in shapes]

    def _colliding(self, T_world_palm, u, shapes, obj) -> list[LinkShape]:
        poses = self.link_transforms(u, T_world_palm)
        request = fcl.CollisionRequest()
        return [s for s, o in zip(shapes, self._collision_objects(shapes, poses))
                if fcl.collide(o, obj, request, fcl.CollisionResult())]

    def _motion(self, T_world_palm, u_a, u_b, shapes) -> float:
        """Largest displacement (m) of any shape's bounding-box corner between u_a and u_b."""
        pa, pb = self.link_transforms(u_a, T_world_palm), self.link_transforms(u_b, T_world_palm)
        out = 0.0
        for s in shapes:
            i = self._link_index[s.link]
            corners = np.c_[self._probe[id(s)], np.ones(8)] @ s.T_link_shape.T
            out = max(out, float(np.max(np.linalg.norm(corners @ (pa[i] - pb[i]).T, axis=1))))
        return out

    def _close_group(self, T_world_palm, u0, direction, shapes, obj, max_steps, resolution):
        """Closing parameter t (u = u0 + t * direction) where the shapes first touch the object, and
        the shapes touching there ([] when the limit is reached without contact)."""
        moving = direction != 0
        room = np.where(direction[moving] > 0, self.u_upper[moving] - u0[moving], self.u_lower[moving] - u0[moving])
        t_max = max(float(np.min(room / direction[moving])), 0.0)
        hit = self._colliding(T_world_palm, u0, shapes, obj)
        if hit:  # already touching (or penetrating) at the pre-shape: the finger does not move
            return 0.0, hit
        t_free = 0.0
        for step in range(1, max_steps + 1):
            t = t_max * step / max_steps
            hit = self._colliding(T_world_palm, u0 + t * direction, shapes, obj)
            if hit:
                break
            t_free = t
        else:
            return t_max, []
        t_hit = t
        while self._motion(T_world_palm, u0 + t_free * direction, u0 + t_hit * direction, shapes) > resolution:
            t_mid = 0.5 * (t_free + t_hit)
            mid_hit = self._colliding(T_world_palm, u0 + t_mid * direction, shapes, obj)
            if mid_hit:
                t_hit, hit = t_mid, mid_hit
            else:
                t_free = t_mid
        return t_free, hit

    def _contact(self, shapes, poses, obj, obj_mesh, T_world_obj, finger: str) -> HandContact:
        """Contact of one link: fcl's nearest object point (or contact point if penetrating), projected
        onto the mesh; the inward normal is the flipped normal of the nearest face (at an edge or a
        vertex, of the adjacent face that best faces the finger)."""
        best = None
        for s, o in zip(shapes, self._collision_objects(shapes, poses)):
            result = fcl.DistanceResult()
            d = fcl.distance(o, obj, fcl.DistanceRequest(enable_nearest_points=True), result)
            p_link, p_object = (np.asarray(p, dtype=float) for p in result.nearest_points)
            approach = p_object - p_link  # finger -> object, the direction the finger pushes
            if d <= 0:  # penetration: fcl gives no nearest points, use a contact point instead
                collision = fcl.CollisionResult()
                fcl.collide(o, obj, fcl.CollisionRequest(enable_contact=True), collision)
                d = -max(c.penetration_depth for c in collision.contacts)
                p_object, approach = np.asarray(collision.contacts[0].pos, dtype=float), np.zeros(3)
            if best is None or d < best[0]:
                best = (d, p_object, approach)
        R_world_obj, p_world_obj = T_world_obj[:3, :3], T_world_obj[:3, 3]
        p_obj = R_world_obj.T @ (best[1] - p_world_obj)
        closest, _, triangle = trimesh.proximity.closest_point(obj_mesh, p_obj[None, :])
        inward = -_adjacent_face_normals(obj_mesh, closest[0], int(triangle[0]))
        n_obj = inward[np.argmax(inward @ (R_world_obj.T @ best[2]))]
        position = R_world_obj @ closest[0] + p_world_obj
        return HandContact(position, R_world_obj @ n_obj, shapes[0].link, finger)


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


def _fcl_mesh_object(mesh: trimesh.Trimesh, T_world_obj: np.ndarray) -> fcl.CollisionObject:
    """An fcl BVH mesh of ``mesh`` at T_world_obj."""
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise RobotError("expected a non-empty trimesh.Trimesh", field="obj_mesh")
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64))
    model.endModel()
    return fcl.CollisionObject(model, fcl_transform(T_world_obj))
