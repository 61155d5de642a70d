"""The collision world: the robot (and an attached object) against the scene and itself, on fcl.

Every query runs in two phases. A compiled broad phase (:mod:`graspplan.scene.broad_phase`, with
the forward kinematics inline for robot configurations) drops every pair that cannot touch
(exact-conservative): bounding spheres against the oriented bounding boxes of scene objects,
spheres then capsules between robot shapes (two shapes that are exactly capsules or spheres are
decided right there), then a separating-axis test on the exact shapes. fcl's narrow phase decides
the pairs that remain, stopping at a configuration's first contact when only a verdict is asked,
so a collision-free configuration rarely needs fcl at all. An fcl broadphase manager (dynamic
AABB tree) over the obstacles answers point-clearance queries.

Mesh objects are fcl BVH surfaces, as pybullet's static triangle meshes are: a robot shape lying
wholly inside a mesh object, touching none of its triangles, is not reported. Primitives and
robot shapes are solids.

The moving set is the robot's collision shapes plus, while an object is attached, that object
(rigidly fixed to the palm). Pairs that are checked:
- every robot shape against every static scene object (obstacles and the target unless it is
  attached); while :meth:`CollisionWorld.closing` is active, finger links against the target are
  skipped;
- robot shape pairs on different links unless the allowed-collision matrix allows them;
- the attached object against the obstacles and against every robot link except the hand's.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Iterator

import fcl
import numpy as np

from graspplan.errors import SceneError
from graspplan.robot.geometry import fcl_transform
from graspplan.robot.kinematics import kernel_array
from graspplan.scene.acm import AllowedCollisionMatrix, acm_for, shape_pairs
from graspplan.scene.broad_phase import (
    ENV,
    SELF_HIT,
    Candidates,
    MovingTable,
    PairTable,
    StaticTable,
    box_distances,
    moving_table,
    pair_table,
    pose_candidates,
    robot_candidates,
    static_table,
)
from graspplan.scene.geometry import fcl_object_geometry, object_shape
from graspplan.scene.objects import SceneObject
from graspplan.scene.shapes import RobotShapes, set_pose

_POINT_RADIUS_M = 1e-9  # a point as an fcl sphere


def _check_hand_pose(T_world_palm, u_hand) -> tuple[np.ndarray, np.ndarray]:
    """Floating-hand arguments as float arrays; SceneError if not finite."""
    T = np.asarray(T_world_palm, dtype=float)
    u = np.asarray(u_hand, dtype=float)
    if T.shape[-2:] != (4, 4) or not np.isfinite(T).all():
        raise SceneError(f"expected finite (4, 4) palm poses, got shape {T.shape}", field="T_world_palm")
    if not np.isfinite(u).all():
        raise SceneError("hand coordinates must be finite", field="u_hand")
    return T, u


@dataclass(frozen=True, eq=False)
class _StaticSet:
    """Static scene objects with their fcl objects and the broad phase's table of them.

    Attributes:
        objects: the scene objects (n,).
        fcl_objects: placed fcl objects (n,).
        table: bounding boxes, poses and exact shapes (:class:`StaticTable`).
    """

    objects: tuple[SceneObject, ...]
    fcl_objects: tuple[fcl.CollisionObject, ...]
    table: StaticTable

    @classmethod
    def build(cls, objects: tuple[SceneObject, ...], fcl_objects: tuple[fcl.CollisionObject, ...]) -> _StaticSet:
        """From objects and their fcl objects (already placed at the objects' poses)."""
        return cls(objects=objects, fcl_objects=tuple(fcl_objects), table=static_table(objects))

    def box_distance(self, points_world: np.ndarray) -> np.ndarray:
        """Distance [m] from points (m, 3) to each bounding box, shape (m, n); 0 inside."""
        t = self.table
        return box_distances(kernel_array(np.asarray(points_world, dtype=float).reshape(-1, 3)), t.T_obj_world,
                             t.box_centre, t.box_half)


@dataclass(frozen=True, eq=False)
class _Query:
    """What one kind of query checks: some moving shapes, their scene pairs and self pairs.

    Attributes:
        rows: (r,) moving-set indices of the shapes taking part.
        env_mask: (r, n_static) scene pairs checked.
        pairs: (p, 2) moving-set indices of the self pairs checked.
        moving, checks: the broad phase's tables of the shapes and of the pairs.
    """

    rows: np.ndarray
    env_mask: np.ndarray
    pairs: np.ndarray
    moving: MovingTable
    checks: PairTable

    @classmethod
    def build(cls, shapes: RobotShapes, env_mask, rows, pairs, frame=None, T_frame_shape=None) -> _Query:
        rows = np.asarray(rows, dtype=np.int64)
        pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        env_mask = np.asarray(env_mask, dtype=bool)[rows]
        return cls(rows=rows, env_mask=env_mask, pairs=pairs,
                   moving=moving_table(shapes, rows, frame, T_frame_shape),
                   checks=pair_table(shapes, rows, pairs, env_mask))


class CollisionWorld:
    """Collision and distance queries of a robot in a scene.

    Args:
        robot: a :class:`graspplan.robot.RobotModel` (with ``hand``).
        obstacles: the static obstacles.
        target: the object to grasp (static until :meth:`attach`).
        acm: the allowed-collision matrix; default: derived from the robot once per process.

    Attributes:
        collision_checks: configurations (or floating-hand poses) checked so far, for statistics.
    """

    def __init__(self, robot, obstacles, target: SceneObject, *, acm: AllowedCollisionMatrix | None = None):
        self.robot = robot
        self.hand = robot.hand
        self.obstacles = tuple(obstacles)
        self.target = target
        self._shapes = RobotShapes.from_robot(robot)
        self.acm = acm if acm is not None else acm_for(robot, self._shapes)
        self._hand_links = frozenset(self.hand.link_names)
        self._finger_links = self._hand_links - {self.hand.palm_link}
        self._palm_index = robot.link_names.index(self.hand.palm_link)
        self._robot_pairs = np.array(
            [
                (i, j)
                for i, j in shape_pairs(self._shapes)
                if not self.acm.allows(self._shapes.links[i], self._shapes.links[j])
            ],
            dtype=int,
        ).reshape(-1, 2)
        self._obstacle_set = _StaticSet.build(
            self.obstacles,
            tuple(fcl.CollisionObject(fcl_object_geometry(o), fcl_transform(o.T_world_obj)) for o in self.obstacles),
        )
        target_geometry = fcl_object_geometry(target)  # built once, shared by the static and attached roles
        self._target_static = fcl.CollisionObject(target_geometry)
        self._target_attached = fcl.CollisionObject(target_geometry)
        self._manager = fcl.DynamicAABBTreeCollisionManager()
        self._manager.registerObjects(list(self._obstacle_set.fcl_objects))
        self._manager.setup()
        self._T_palm_attached: np.ndarray | None = None
        self._T_world_target = np.array(target.T_world_obj, dtype=float)
        self._closing = False
        self._T_world_base = np.array(robot.T_world_base, dtype=float)
        self._chain = robot.kinematics.tables
        self.collision_checks = 0
        self._rebuild()

    # ----- state: closing permission and the attached object -----

    @property
    def attached(self) -> bool:
        """Whether the target is attached to the palm."""
        return self._T_palm_attached is not None

    @property
    def T_world_target(self) -> np.ndarray:
        """(4, 4) current pose of the target while it is not attached."""
        return self._T_world_target.copy()

    @contextmanager
    def closing(self) -> Iterator[CollisionWorld]:
        """Allow finger-target contact inside the block (the hand closing on the target)."""
        previous = self._closing
        self._closing = True
        self._rebuild()
        try:
            yield self
        finally:
            self._closing = previous
            self._rebuild()

    def attach(self, T_palm_obj: np.ndarray) -> None:
        """Attach the target to the palm at ``T_palm_obj`` (4, 4): it now moves with the hand.

        The attached target is checked against the obstacles and the arm links, not the hand's.
        """
        T = np.asarray(T_palm_obj, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise SceneError(f"expected a finite (4, 4) transform, got shape {T.shape}", field="T_palm_obj")
        self._T_palm_attached = T.copy()
        self._rebuild()

    def detach(self, q: np.ndarray | None = None) -> None:
        """Release the target: placed where the palm holds it at ``q``, or back at its start pose."""
        if self._T_palm_attached is None:
            raise SceneError("no object is attached", field="detach")
        if q is not None:
            T_world_palm = self.robot.link_transforms(np.asarray(q, dtype=float))[self._palm_index]
            self._T_world_target = T_world_palm @ self._T_palm_attached
        else:
            self._T_world_target = np.array(self.target.T_world_obj, dtype=float)
        self._T_palm_attached = None
        self._rebuild()

    def _rebuild(self) -> None:
        """Recompute the static set, the moving set and the queries after a state change."""
        shapes = self._shapes
        statics = list(self.obstacles)
        static_fcl = list(self._obstacle_set.fcl_objects)
        if self._T_palm_attached is None:
            statics.append(replace(self.target, T_world_obj=self._T_world_target))
            self._target_static.setTransform(fcl_transform(self._T_world_target))
            static_fcl.append(self._target_static)
        self._static = _StaticSet.build(tuple(statics), tuple(static_fcl))
        env_mask = np.ones((len(shapes), len(statics)), dtype=bool)
        if self._closing and self._T_palm_attached is None:
            for i, link in enumerate(shapes.links):
                env_mask[i, -1] = link not in self._finger_links
        self_pairs = [tuple(p) for p in self._robot_pairs]
        moving = shapes
        if self._T_palm_attached is not None:
            target = self.target
            kind, params = object_shape(target)
            moving = shapes + RobotShapes.from_parts(
                [target.name], [self._palm_index], [self._T_palm_attached], [kind], [params],
                [target.mesh.vertices], [self._target_attached])
            env_mask = np.vstack([env_mask, np.ones((1, len(statics)), dtype=bool)])
            self_pairs += [(i, len(shapes)) for i, link in enumerate(shapes.links) if link not in self._hand_links]
        self._moving = moving
        self._env_mask = env_mask
        self._self_pairs = np.array(self_pairs, dtype=np.int64).reshape(-1, 2)
        tree = self.robot.kinematics
        self._robot_query = _Query.build(
            moving, env_mask, np.arange(len(moving)), self._self_pairs, frame=tree.link_frame[moving.link_index],
            T_frame_shape=tree.link_offset[moving.link_index] @ moving.T_link_shape)
        hand_rows = [i for i, n in enumerate(shapes.links) if n in self._hand_links]
        self._hand_link_row = np.array([self.hand.link_names.index(shapes.links[i]) for i in hand_rows], dtype=int)
        hand_set = set(hand_rows)
        hand_pairs = [p for p in self._robot_pairs if p[0] in hand_set and p[1] in hand_set]
        self._hand_query = _Query.build(moving, env_mask, hand_rows, hand_pairs)

    # ----- core: broad phase and narrow phase -----

    def _moving_poses(self, T_world_links: np.ndarray) -> np.ndarray:
        """(m, k, 4, 4) poses of the moving set from link poses (m, n_links, 4, 4)."""
        return self._moving.world_poses(T_world_links)

    def _place(self, row: int, T: np.ndarray) -> fcl.CollisionObject:
        return set_pose(self._moving.objects[row], T)

    def _narrow(self, candidates: Candidates, query: _Query, *, first_only: bool):
        """Run fcl on the broad phase's candidate pairs.

        Returns:
            (hit (m,) bool, pairs: list of (config, name_a, name_b)).
        """
        pairs, poses, decided = candidates
        hit = decided.copy()
        names, rows, self_pairs = self._moving.links, query.rows, query.pairs
        static = self._static
        found: list[tuple[int, str, str]] = []
        request = fcl.CollisionRequest()
        for n, (c, kind, x, y) in enumerate(pairs.tolist()):
            if first_only and hit[c]:
                continue
            if kind == ENV:
                a, b = self._place(rows[x], poses[n, 0]), static.fcl_objects[y]
                pair = (c, names[rows[x]], static.objects[y].name)
            else:
                i, j = self_pairs[x]
                pair = (c, names[i], names[j])
                if kind == SELF_HIT:  # two exact capsules that overlap
                    found.append(pair)
                    continue
                a, b = self._place(i, poses[n, 0]), self._place(j, poses[n, 1])
            if fcl.collide(a, b, request, fcl.CollisionResult()):
                hit[c] = True
                found.append(pair)
        return hit, found

    def _check_configurations(self, Q: np.ndarray) -> np.ndarray:
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.robot.n_dof:
            raise SceneError(f"expected configurations of shape (m, {self.robot.n_dof}), got {Q.shape}", field="q")
        if not np.isfinite(Q).all():  # NaN would slip through every bound test as "free"
            raise SceneError("configurations must be finite", field="q")
        return np.ascontiguousarray(Q)

    def _robot_candidates(self, Q: np.ndarray, *, first_only: bool) -> Candidates:
        query = self._robot_query
        return robot_candidates(self._check_configurations(Q), self._T_world_base, self._chain, query.moving,
                                self._static.table, query.checks, first_only)

    def _robot_shape_poses(self, Q: np.ndarray) -> np.ndarray:
        return self._moving_poses(self.robot.link_transforms_batch(self._check_configurations(Q)))

    # ----- robot queries -----

    def in_collision_batch(self, Q: np.ndarray) -> np.ndarray:
        """Collision verdicts (m,) bool for configurations Q (m, n_dof): environment + self."""
        candidates = self._robot_candidates(Q, first_only=True)
        self.collision_checks += len(candidates.decided)
        return self._narrow(candidates, self._robot_query, first_only=True)[0]

    def in_collision(self, q: np.ndarray) -> bool:
        """Whether configuration q (n_dof,) touches the scene, the target or itself."""
        return bool(self.in_collision_batch(np.asarray(q, dtype=float)[None])[0])

    def colliding_pairs(self, q: np.ndarray) -> tuple[tuple[str, str], ...]:
        """Every colliding (link or attached object, object or link) pair at q, sorted, unique."""
        candidates = self._robot_candidates(np.asarray(q, dtype=float)[None], first_only=False)
        _, found = self._narrow(candidates, self._robot_query, first_only=False)
        return tuple(sorted({(x, y) for _, x, y in found}))

    def _min_distance(self, T_shapes: np.ndarray, query: _Query, cap: float, *, free: bool = False) -> float:
        """Minimum distance [m] of the query's shapes at T_shapes (r, 4, 4) to the static set, at
        most ``cap``.

        Negative (minus the deepest fcl penetration) or 0 when in collision. Pairs are visited in
        order of their bound-based lower bound and the search stops once that reaches the best
        (the cap to begin with). ``free``: the shapes are known to touch nothing (the collision
        query said so), so no pair needs fcl's collision test before its distance.
        """
        mv, static, rows = self._moving, self._static, query.rows
        centres = np.einsum("kij,kj->ki", T_shapes[:, :3, :3], mv.centre_shape[rows]) + T_shapes[:, :3, 3]
        lower = self._static.box_distance(centres) - mv.radius[rows, None]
        lower = np.where(query.env_mask, lower, np.inf)
        best = float(cap)
        request = fcl.DistanceRequest(enable_signed_distance=True)
        collide_request = fcl.CollisionRequest(num_max_contacts=16, enable_contact=True)
        deepest = None
        for flat in np.argsort(lower, axis=None):
            s, e = np.unravel_index(flat, lower.shape)
            if lower[s, e] >= best or not np.isfinite(lower[s, e]):
                break
            obj = self._place(rows[s], T_shapes[s])
            result = fcl.CollisionResult()
            if not free and fcl.collide(obj, static.fcl_objects[e], collide_request, result):
                depth = max((c.penetration_depth for c in result.contacts), default=0.0)
                deepest = depth if deepest is None else max(deepest, depth)
                best = min(best, 0.0)
                continue
            d = fcl.distance(obj, static.fcl_objects[e], request, fcl.DistanceResult())
            best = min(best, max(float(d), 0.0))
        if deepest is not None:
            return -float(deepest)
        return float(best)

    def distance(self, q: np.ndarray) -> float:
        """Minimum distance [m] between the robot (and attached object) and the scene; <= 0 in collision.

        Only pairs that :meth:`in_collision` checks against the scene count; self-distance is not
        included. In collision the value is minus the deepest penetration fcl reports (or 0).
        """
        T_shapes = self._robot_shape_poses(np.asarray(q, dtype=float)[None])[0]
        return self._min_distance(T_shapes, self._robot_query, np.inf)

    def clearance(self, points_world: np.ndarray, *, cap: float = np.inf) -> np.ndarray:
        """Distance [m] from each point (m, 3) to the nearest obstacle (the target excluded); 0 inside.

        With ``cap`` [m], the distance is min(distance, cap): a point whose bounding-box distances
        all reach the cap needs no fcl query (the bounding boxes hold the obstacles).
        """
        points = np.asarray(points_world, dtype=float).reshape(-1, 3)
        static = self._obstacle_set
        if not static.objects:
            return np.full(len(points), float(cap))
        lower = static.box_distance(points)  # (m, n): the object lies inside its box
        probe = fcl.CollisionObject(fcl.Sphere(_POINT_RADIUS_M))
        out = np.full(len(points), float(cap))
        for k in np.flatnonzero(lower.min(axis=1) < cap):
            p = points[k]
            probe.setTranslation(p)
            data = fcl.DistanceData(fcl.DistanceRequest())
            self._manager.distance(probe, data, fcl.defaultDistanceCallback)
            d = max(float(data.result.min_distance), 0.0)
            if d > 0.0:
                # fcl's meshes are surfaces: a point inside a mesh obstacle is at distance 0
                for e in np.flatnonzero(lower[k] == 0.0):
                    obj = static.objects[e]
                    if obj.primitive is None:
                        T_obj_world = static.table.T_obj_world[e]
                        p_obj = T_obj_world[:3, :3] @ p + T_obj_world[:3, 3]
                        if obj.mesh.contains(p_obj[None])[0]:
                            d = 0.0
                            break
            out[k] = min(d, cap)
        return out

    # ----- the floating hand -----

    def _hand_candidates(self, T_shapes: np.ndarray, *, first_only: bool) -> Candidates:
        query = self._hand_query
        return pose_candidates(T_shapes, query.moving, self._static.table, query.checks, first_only)

    def _hand_shape_poses(self, T_world_palms: np.ndarray, U: np.ndarray) -> np.ndarray:
        """(m, r, 4, 4) hand shape poses of palm poses (m, 4, 4) or (4, 4), hand coordinates U
        (m, n_actuated) or (n_actuated,): one pose and a batch are computed alike, to the bit."""
        T_world_palms, U = _check_hand_pose(T_world_palms, np.atleast_2d(U))
        if U.shape[-1] != self.hand.n_actuated:
            raise SceneError(f"expected {self.hand.n_actuated} hand coordinates, got shape {U.shape}", field="u_hand")
        T_links = self.hand.link_transforms_batch(U, T_world_palms)
        return T_links[:, self._hand_link_row] @ self._moving.T_link_shape[self._hand_query.rows]

    def hand_in_collision(self, T_world_palm: np.ndarray, u_hand: np.ndarray) -> bool:
        """Whether the hand alone, palm at T_world_palm (4, 4) with hand coordinates u_hand
        (n_actuated,), touches the scene (the target too, except fingers while closing) or itself."""
        return bool(self.hand_in_collision_batch(T_world_palm, u_hand)[0])

    def hand_in_collision_batch(self, T_world_palms: np.ndarray, U: np.ndarray) -> np.ndarray:
        """:meth:`hand_in_collision` for m floating-hand poses at once: T_world_palms (m, 4, 4) (or
        one (4, 4) for all), U (m, n_actuated) -> (m,) bool."""
        T_shapes = self._hand_shape_poses(T_world_palms, U)
        self.collision_checks += len(T_shapes)
        return self._narrow(self._hand_candidates(T_shapes, first_only=True), self._hand_query, first_only=True)[0]

    def hand_colliding_pairs(self, T_world_palm: np.ndarray, u_hand: np.ndarray) -> tuple[tuple[str, str], ...]:
        """Every colliding pair of the floating hand (see :meth:`hand_in_collision`)."""
        T_shapes = self._hand_shape_poses(T_world_palm, u_hand)
        _, found = self._narrow(self._hand_candidates(T_shapes, first_only=False), self._hand_query, first_only=False)
        return tuple(sorted({(x, y) for _, x, y in found}))

    def hand_distance(self, T_world_palm: np.ndarray, u_hand: np.ndarray, *, cap: float = np.inf,
                      free: bool = False) -> float:
        """Minimum distance [m] of the floating hand to the scene (as :meth:`distance`); with ``cap``
        [m] >= 0, min(distance, cap), and pairs whose bounds are at least ``cap`` apart are not
        measured. ``free``: :meth:`hand_in_collision` is known to be False at this pose, so the
        distance is measured without collision tests (the same value, faster)."""
        return self._min_distance(self._hand_shape_poses(T_world_palm, u_hand)[0], self._hand_query, cap, free=free)
