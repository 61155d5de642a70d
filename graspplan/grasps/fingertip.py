"""Fingertip grasps with chosen contacts: contact points first, then the finger inverse kinematics
that puts the fingertips there (the classic planning of a fully actuated hand, as for the
Salisbury hand: Mason and Salisbury 1985; Murray, Li and Sastry 1994, ch. 5).

In the object frame:

1. sample surface points (area-weighted, from the seed), with their inward normals;
2. draw sets of one point per finger and keep those best by the objective: ``"epsilon"`` (the
   Ferrari-Canny epsilon_l1 of point contacts with friction there) or ``"force"`` (the smallest
   largest normal force that holds the object's weight, :func:`graspplan.grasp.grasp_forces`);
3. for each kept set, put the hand there: the palm and the fingers' actuated coordinates are
   solved together by damped least squares so that each fingertip sphere's centre lies on the
   outward normal of its point at the tip radius (the sphere then touches the surface at the
   point), within the actuator limits; starts: the palm out along the contacts' mean outward
   normal, the fingers assigned to the points in their angular order about that axis (each
   cyclic assignment once), the hand's other fingers held in the pre-shape;
4. reject hands that reach the object with anything but the fingertips, dig a fingertip in, or
   hit themselves (:class:`~graspplan.grasps.hand_object.HandObjectChecker`); evaluate the rest as
   approach-and-close grasps are (force closure, epsilon_l1, volume, singular values).

A fingertip is the sphere (or a capsule's end cap) of a finger's last link. Only hands whose fingers
each move their fingertip by at least three actuated coordinates can place it anywhere near, so
only those are offered this (a Barrett finger has two). The result is a
:class:`~graspplan.grasps.grasp_set.GraspSet` like the synthesised ones; its grasps' ``u`` are the
IK solution (no closing), ``source`` is :data:`FINGERTIP_SOURCE`.
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass

import numpy as np
import trimesh

from graspplan.errors import InputError
from graspplan.grasps.grasp_set import GraspSet
from graspplan.grasps.hand_object import HandObjectChecker
from graspplan.grasps.hypotheses import SOURCES
from graspplan.grasps.synthesis import ObjectModel, check_mesh, torque_scale_of

log = logging.getLogger(__name__)

FINGERTIP_SOURCE = len(SOURCES)
"""``GraspSet.source`` of fingertip grasps (after the approach-ray sources of :data:`SOURCES`)."""
MIN_FINGER_DOF = 3
OBJECTIVES = ("epsilon", "force")


@dataclass(frozen=True)
class FingertipParams:
    """How to plan fingertip grasps.

    Attributes:
        seed: seeds the surface samples and the contact sets drawn.
        surface_points: candidate contact points sampled on the object.
        contact_sets: sets of one point per finger drawn from them and scored.
        keep: how many of the best sets are given to the finger IK.
        objective: "epsilon" (largest epsilon_l1 first) or "force" (smallest largest normal force
            holding the weight first).
        mass: kg, the weight the "force" objective holds.
        friction: Coulomb coefficient of the contacts.
        preshape: the hand's pre-shape (the unused fingers stay in it; the IK starts from it).
        palm_distance: how far out along the mean outward normal [m] of the contacts the palm's
            grasp centre (tcp) starts.
        ik_iterations, ik_tolerance: damped least-squares iterations per start, and the largest
            fingertip error [m] accepted.
        tip_penetration: a fingertip may overlap the object by at most this [m] (elsewhere, the
            surface curving into it).
        cone_edges: friction cone edges for the quality measures.
    """

    seed: int = 0
    surface_points: int = 200
    contact_sets: int = 600
    keep: int = 40
    objective: str = "epsilon"
    mass: float = 0.25
    friction: float = 0.5
    preshape: str = "open"
    palm_distance: float = 0.03
    ik_iterations: int = 80
    ik_tolerance: float = 1e-3
    tip_penetration: float = 5e-4
    cone_edges: int = 8

    def __post_init__(self):
        for name in ("surface_points", "contact_sets", "keep", "ik_iterations", "cone_edges"):
            if not int(getattr(self, name)) >= 1:
                raise InputError(f"expected an integer >= 1, got {getattr(self, name)!r}", source="FingertipParams",
                                 field=name)
        for name in ("mass", "friction", "palm_distance", "ik_tolerance", "tip_penetration"):
            if not getattr(self, name) >= 0.0:
                raise InputError(f"expected a number >= 0, got {getattr(self, name)!r}", source="FingertipParams",
                                 field=name)
        if self.objective not in OBJECTIVES:
            raise InputError(f"expected one of {', '.join(OBJECTIVES)}, got {self.objective!r}",
                             source="FingertipParams", field="objective")


@dataclass(frozen=True)
class Fingertip:
    """A finger's fingertip: the finger's index, its last link, the tip sphere's centre (3,) in that
    link's frame [m] and radius [m], and the actuated coordinates (indices into u) moving it."""

    finger: int
    link: str
    centre_link: np.ndarray
    radius: float
    actuators: np.ndarray


def fingertips(robot) -> tuple[Fingertip, ...]:
    """The fingertips of ``robot.hand``; InputError when a finger has no round tip or fewer than
    three actuated coordinates moving it (such a hand cannot place its tips at chosen points)."""
    hand = robot.hand
    out = []
    for k, finger in enumerate(hand.fingers):
        link = finger.link_names[-1]
        shapes = [s for s in robot.collision_shapes if s.link == link and s.kind in ("sphere", "capsule")]
        if not shapes:
            raise InputError(f"finger {finger.name!r}: its last link {link!r} has no sphere or capsule collision "
                             "shape to use as a fingertip", field="fingers")
        shape = max(shapes, key=lambda s: np.linalg.norm(s.T_link_shape[:3, 3]))
        radius = float(shape.params[0])
        centre = shape.T_link_shape[:3, 3].copy()
        if shape.kind == "capsule":  # the end cap farther from the link origin
            axis = shape.T_link_shape[:3, 2] * shape.params[1] / 2
            centre = max(centre + axis, centre - axis, key=np.linalg.norm)
        u_mid = 0.5 * (hand.u_lower + hand.u_upper)
        T_link = hand.link_transforms(u_mid, np.eye(4))[hand.link_names.index(link)]
        J = hand.point_jacobian(u_mid, np.eye(4), link, T_link[:3, :3] @ centre + T_link[:3, 3])
        actuators = np.flatnonzero(np.any(np.abs(J[:3] @ hand.coupling) > 0, axis=0))
        if len(actuators) < MIN_FINGER_DOF:
            raise InputError(f"fingertip grasps need fingers moved by at least {MIN_FINGER_DOF} actuated coordinates; "
                             f"finger {finger.name!r} of hand '{hand.name}' has {len(actuators)}", field="fingers")
        out.append(Fingertip(k, link, centre, radius, actuators))
    return tuple(out)


@dataclass(frozen=True)
class _Placed:
    T_obj_palm: np.ndarray
    u: np.ndarray


class FingertipPlanner:
    """Fingertip grasps of one object by one hand (see the module docstring).

    Args:
        robot: a :class:`graspplan.robot.RobotModel` whose fingers qualify (:func:`fingertips`).
        obj: the object (or its mesh), object frame.
        params: planning parameters.
    """

    def __init__(self, robot, obj: ObjectModel | trimesh.Trimesh, params: FingertipParams | None = None):
        self.params = params or FingertipParams()
        self.robot, self.hand = robot, robot.hand
        self.obj = obj if isinstance(obj, ObjectModel) else ObjectModel.from_mesh(obj, friction=self.params.friction)
        check_mesh(self.obj.mesh)
        if self.params.preshape not in self.hand.preshapes:
            raise InputError(f"unknown pre-shape {self.params.preshape!r}; available: {', '.join(self.hand.preshapes)}",
                             field="preshape")
        self.tips = fingertips(robot)
        self.checker = HandObjectChecker(robot, self.obj.mesh)
        self._tip_shapes = np.array([s.link in {t.link for t in self.tips} for s in
                                     (s for s in robot.collision_shapes if s.link in self.hand.link_names)])
        self.torque_scale = torque_scale_of(self.obj)
        self._link_row = {name: i for i, name in enumerate(self.hand.link_names)}

    # -- contact sets -------------------------------------------------------------------------------

    def contact_sets(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(points (s, k, 3), inward normals (s, k, 3), objective values (s,), best first) of the
        kept contact sets, one point per fingertip."""
        from graspplan.grasp import Contact, analyze, grasp_forces

        params, mesh = self.params, self.obj.mesh
        points, faces = trimesh.sample.sample_surface(mesh, params.surface_points, seed=rng)
        normals = -mesh.face_normals[faces]
        k = len(self.tips)
        picks = np.array([rng.choice(len(points), size=k, replace=False) for _ in range(params.contact_sets)])
        weight = np.array([0.0, 0.0, -9.81 * params.mass, 0.0, 0.0, 0.0])
        scores = np.full(len(picks), -np.inf)
        for row, pick in enumerate(picks):
            contacts = [Contact(position=points[i], normal=normals[i], model="point_friction",
                                friction=self.obj.friction) for i in pick]
            if params.objective == "epsilon":
                result = analyze(contacts, center_of_mass=self.obj.center_of_mass, torque_scale=self.torque_scale,
                                 metrics={"epsilon_l1"}, cone_edges=params.cone_edges)
                if result.force_closure:
                    scores[row] = float(result.epsilon_l1)
            else:
                solution = grasp_forces(contacts, weight, center_of_mass=self.obj.center_of_mass,
                                        torque_scale=self.torque_scale, cone_edges=params.cone_edges)
                if solution.feasible:
                    scores[row] = -solution.max_normal_force
        order = np.argsort(-scores, kind="stable")
        order = order[np.isfinite(scores[order])][: params.keep]
        return points[picks[order]], normals[picks[order]], scores[order]

    # -- placing the hand ---------------------------------------------------------------------------

    def _tip_positions(self, u: np.ndarray, T_obj_palm: np.ndarray) -> np.ndarray:
        T = self.hand.link_transforms(u, T_obj_palm)
        return np.array([T[self._link_row[t.link], :3, :3] @ t.centre_link + T[self._link_row[t.link], :3, 3]
                         for t in self.tips])

    def _starts(self, points: np.ndarray, normals: np.ndarray):
        """Initial palm poses T_obj_palm (4, 4) with the fingertip order to use: the tcp out along
        the mean outward normal, its z axis toward the contacts, turned so that the fingers' tips
        (at the pre-shape) lie in the angular order of the points, each cyclic assignment once."""
        hand = self.hand
        outward = -normals.mean(axis=0)
        if np.linalg.norm(outward) < 1e-9:
            outward = np.cross(points[1] - points[0], points[2 % len(points)] - points[0])
        z = -outward / np.linalg.norm(outward)
        centroid = points.mean(axis=0)
        helper = np.eye(3)[int(np.argmin(np.abs(z)))]
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        u0 = np.asarray(hand.preshapes[self.params.preshape], dtype=float)
        tips_tcp = self._tip_positions(u0, np.linalg.inv(hand.T_palm_tcp))  # fingertips in the tcp frame
        tip_angle = np.arctan2(tips_tcp[:, 1], tips_tcp[:, 0])
        rel = points - centroid
        point_angle = np.arctan2(rel @ y, rel @ x)
        tip_order, point_order = np.argsort(tip_angle), np.argsort(point_angle)
        k = len(points)
        for shift in range(k):
            assignment = np.empty(k, dtype=int)  # assignment[tip] = point index
            assignment[tip_order] = point_order[(np.arange(k) + shift) % k]
            # roll: turn the tcp about z so that the first tip's angle meets its point's
            roll = point_angle[assignment[tip_order[0]]] - tip_angle[tip_order[0]]
            c, s = np.cos(roll), np.sin(roll)
            R = np.column_stack([c * x + s * y, -s * x + c * y, z])
            T_obj_tcp = np.eye(4)
            T_obj_tcp[:3, :3] = R
            T_obj_tcp[:3, 3] = centroid - self.params.palm_distance * z
            yield T_obj_tcp @ np.linalg.inv(hand.T_palm_tcp), assignment

    def place(self, points: np.ndarray, normals: np.ndarray) -> _Placed | None:
        """The hand (palm pose and u) putting each fingertip sphere on its point, from the starts of
        :meth:`_starts`; None when no start converges within the limits."""
        hand, params = self.hand, self.params
        u0 = np.asarray(hand.preshapes[params.preshape], dtype=float)
        moving = np.unique(np.concatenate([t.actuators for t in self.tips]))
        for T_start, assignment in self._starts(points, normals):
            targets = points[assignment] - np.array([t.radius for t in self.tips])[:, None] * normals[assignment]
            placed = self._solve(T_start, u0, moving, targets)
            if placed is not None:
                return placed
        return None

    def _solve(self, T_obj_palm: np.ndarray, u: np.ndarray, moving: np.ndarray, targets: np.ndarray) -> _Placed | None:
        """Damped least squares over (palm twist (6,), u[moving]) to bring the tip centres onto the
        targets (k, 3); the actuated coordinates stay within their limits."""
        hand, params = self.hand, self.params
        T, u = T_obj_palm.copy(), u.copy()
        damping = 1e-4
        for _ in range(params.ik_iterations):
            tips = self._tip_positions(u, T)
            if np.max(np.linalg.norm((targets - tips), axis=1)) <= params.ik_tolerance:
                return _Placed(T, u)
            J = np.vstack([np.column_stack([_palm_point_jacobian(p - T[:3, 3]),
                                            (hand.point_jacobian(u, T, t.link, p)[:3] @ hand.coupling)[:, moving]])
                           for t, p in zip(self.tips, tips)])
            error = (targets - tips).ravel()
            step = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(error)), error)
            largest = np.max(np.abs(step))
            if largest > 0.2:
                step *= 0.2 / largest
            v, w = step[:3], step[3:6]
            angle = np.linalg.norm(w)
            if angle > 0:
                K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / angle
                R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
                T[:3, :3] = R @ T[:3, :3]
            T[:3, 3] += v
            u[moving] = np.clip(u[moving] + step[6:], hand.u_lower[moving], hand.u_upper[moving])
        return None

    # -- checking and scoring ---------------------------------------------------------------------

    def _check(self, placed: _Placed) -> str:
        """"" if the placed hand touches the object with its fingertips only (none deeper than the
        allowed penetration) and not itself; else the reason."""
        checker = self.checker
        checker.place(placed.u, placed.T_obj_palm)
        if checker.touching(~self._tip_shapes):
            return "hand_penetration"
        if checker.self_collision():
            return "self_collision"
        for tip in self.tips:
            gap = checker.separation(tip.link)
            if gap is None and self._tip_depth(placed, tip) > self.params.tip_penetration:
                return "tip_penetration"
        return ""

    def _tip_depth(self, placed: _Placed, tip: Fingertip) -> float:
        """How deep [m] the fingertip sphere lies in the object (0 when outside)."""
        T = self.hand.link_transforms(placed.u, placed.T_obj_palm)[self._link_row[tip.link]]
        centre = T[:3, :3] @ tip.centre_link + T[:3, 3]
        _, distance, _ = trimesh.proximity.closest_point(self.obj.mesh, centre[None])
        inside = bool(self.obj.mesh.contains(centre[None])[0])
        return tip.radius + float(distance[0]) if inside else max(tip.radius - float(distance[0]), 0.0)

    def _contacts(self, placed: _Placed) -> tuple[np.ndarray, np.ndarray]:
        """Contact points (k, 3) and inward normals (k, 3): each fingertip's nearest surface point,
        and the direction from the tip's centre to it."""
        T = self.hand.link_transforms(placed.u, placed.T_obj_palm)
        centres = np.array([T[self._link_row[t.link], :3, :3] @ t.centre_link + T[self._link_row[t.link], :3, 3]
                            for t in self.tips])
        closest, _, faces = trimesh.proximity.closest_point(self.obj.mesh, centres)
        toward = closest - centres
        norm = np.linalg.norm(toward, axis=1, keepdims=True)
        inward = np.where(norm > 1e-9, toward / np.maximum(norm, 1e-12), -self.obj.mesh.face_normals[faces])
        # a tip centre inside the object (pressed in): the face normal is the way it pushes
        inside = self.obj.mesh.contains(centres)
        inward[inside] = -self.obj.mesh.face_normals[faces[inside]]
        return closest, inward

    def plan(self) -> GraspSet:
        """The fingertip grasp set (deterministic under the seed)."""
        from graspplan.grasp import Contact, analyze

        params, hand = self.params, self.hand
        rng = np.random.default_rng(params.seed)
        points, normals, _ = self.contact_sets(rng)
        rows, reasons = [], Counter()
        for index, (p, n) in enumerate(zip(points, normals)):
            placed = self.place(p, n)
            if placed is None:
                reasons["ik_failed"] += 1
                continue
            why = self._check(placed)
            if why:
                reasons[why] += 1
                continue
            p_obj, n_obj = self._contacts(placed)
            contacts = [Contact(position=a, normal=b, model="point_friction", friction=self.obj.friction)
                        for a, b in zip(p_obj, n_obj)]
            result = analyze(contacts, center_of_mass=self.obj.center_of_mass, torque_scale=self.torque_scale,
                             cone_edges=params.cone_edges)
            rows.append((index, placed, p_obj, n_obj, result))
        log.info("fingertip grasps of hand '%s': %d of %d contact sets placed (%s)", hand.name, len(rows),
                 len(points), dict(reasons))
        return self._assemble(rows, len(points), reasons)

    def _assemble(self, rows, n_hypotheses: int, reasons: Counter) -> GraspSet:
        hand, params = self.hand, self.params
        n = len(rows)
        link_index = np.array([self._link_row[t.link] for t in self.tips], dtype=np.int64)
        T = np.array([r[1].T_obj_palm for r in rows], dtype=float).reshape(-1, 4, 4)
        approach = (T @ hand.T_palm_tcp)[:, :3, 2] if n else np.zeros((0, 3))
        k = len(self.tips)
        quality = np.array([[float(r[4].epsilon_l1), float(r[4].volume), float(r[4].min_singular_value),
                             float(r[4].isotropy)] for r in rows], dtype=float).reshape(-1, 4)
        return GraspSet(
            hand_name=hand.name, robot_name=self.robot.name, T_palm_tcp=np.asarray(hand.T_palm_tcp, float),
            preshape_names=(params.preshape,), link_names=tuple(hand.link_names), contact_model="point_friction",
            friction=float(self.obj.friction), torsional_friction=0.0,
            center_of_mass=np.asarray(self.obj.center_of_mass, float), torque_scale=self.torque_scale, key="",
            params={"fingertip": {f: getattr(params, f) for f in params.__dataclass_fields__}},
            n_hypotheses=n_hypotheses, rejections=tuple(sorted(reasons.items())),
            reason="" if n else f"none of {n_hypotheses} contact sets gave a fingertip grasp ({dict(reasons)})",
            T_obj_palm=T, u=np.array([r[1].u for r in rows], dtype=float).reshape(-1, hand.n_actuated),
            preshape=np.zeros(n, dtype=np.int64), approach_obj=approach, roll=np.zeros(n), standoff=np.zeros(n),
            source=np.full(n, FINGERTIP_SOURCE, dtype=np.int64),
            hypothesis_index=np.array([r[0] for r in rows], dtype=np.int64),
            force_closure=np.array([bool(r[4].force_closure) for r in rows], dtype=bool),
            epsilon_l1=quality[:, 0].copy(), volume=quality[:, 1].copy(), min_singular_value=quality[:, 2].copy(),
            isotropy=quality[:, 3].copy(),
            contact_offsets=(np.arange(n + 1) * k).astype(np.int64),
            contact_p_obj=np.concatenate([r[2] for r in rows]) if rows else np.zeros((0, 3)),
            contact_n_obj=np.concatenate([r[3] for r in rows]) if rows else np.zeros((0, 3)),
            contact_link=np.tile(link_index, n),
        )


def _palm_point_jacobian(lever: np.ndarray) -> np.ndarray:
    """(3, 6) velocity of a point at ``lever`` (3,) from the palm origin per palm twist (v, w)."""
    return np.column_stack([np.eye(3), -np.array([[0.0, -lever[2], lever[1]], [lever[2], 0.0, -lever[0]],
                                                  [-lever[1], lever[0], 0.0]])])


def fingertip_grasp_set(robot, obj: ObjectModel | trimesh.Trimesh, params: FingertipParams | None = None) -> GraspSet:
    """Fingertip grasps of ``obj`` by ``robot.hand`` with chosen contacts (see the module docstring).

    Raises:
        InputError: a hand whose fingers cannot place their tips (fewer than three actuated
            coordinates per finger, no round tip), a mesh without inside, bad parameters.
    """
    return FingertipPlanner(robot, obj, params).plan()
