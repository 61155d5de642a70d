"""A floating hand against one object, in the object frame, on python-fcl.

Grasp synthesis needs three geometric questions answered many times per hypothesis: how far is
the hand (at a pre-shape and pose) from the object, does it touch it, and does it hit itself. The
hand's collision shapes come from the robot model (``graspplan.robot.geometry.fcl_geometry`` is the
one place that turns them into fcl geometry); the object is a BVH over its mesh. An object resting on
a support (a :class:`~graspplan.geometry.SupportPlane`) also has the support, as a large box whose top
face is the plane, for the hand to keep out of.
"""

from __future__ import annotations

import itertools

import fcl
import numpy as np
import trimesh

from graspplan.geometry.plane import SupportPlane
from graspplan.robot.geometry import shape_object_points
from graspplan.scene.geometry import bvh_from_mesh, fcl_transform

# Half the side [m] of the box standing for a support: far beyond any hand pose synthesis tries
# (a few object sizes plus the hand's reach from the object), so its edges are never in reach.
SUPPORT_HALF_SIZE_M = 5.0


class HandObjectChecker:
    """fcl queries between a robot's floating hand and one object whose frame is the world frame.

    Args:
        robot: a :class:`graspplan.robot.RobotModel`; only ``robot.hand`` and the collision shapes of
            its links are used.
        mesh: the object, object frame [m], watertight.
        support: the plane the object rests on (object frame), or None.
    """

    def __init__(self, robot, mesh: trimesh.Trimesh, support: SupportPlane | None = None):
        from graspplan.robot.geometry import fcl_geometry

        self.hand = robot.hand
        link_row = {name: i for i, name in enumerate(self.hand.link_names)}
        shapes = [s for s in robot.collision_shapes if s.link in link_row]
        self._shape_row = np.array([link_row[s.link] for s in shapes], dtype=int)
        self._shape_link = np.array([s.link for s in shapes], dtype=object)
        self._T_link_shape = np.stack([np.asarray(s.T_link_shape, float) for s in shapes])
        self._shapes = [fcl.CollisionObject(fcl_geometry(s), fcl.Transform()) for s in shapes]
        self._cached_u: np.ndarray | None = None
        self._cached_T = np.zeros((0, 4, 4))
        self._object = fcl.CollisionObject(bvh_from_mesh(mesh), fcl.Transform())
        hull = mesh.convex_hull
        faces = np.column_stack([np.full(len(hull.faces), 3), hull.faces]).ravel()
        self._hull = fcl.CollisionObject(
            fcl.Convex(np.asarray(hull.vertices, float), len(hull.faces), faces), fcl.Transform()
        )
        self.support_obstacles = () if support is None else (support_box(support),)
        self._support = support
        # bounding spheres (shape frame centre, radius [m]) of the shapes and of the hull (object frame),
        # for lower bounds that spare the distance queries of shapes far from the nearest one
        centroids = [s.mesh.vertices.mean(axis=0) for s in shapes]
        self._sphere_centre = np.array(centroids, float).reshape(-1, 3)
        self._sphere_radius = np.array([np.max(np.linalg.norm(s.mesh.vertices - c, axis=1))
                                        for s, c in zip(shapes, centroids)])
        self._hull_centre = np.asarray(hull.vertices, float).mean(axis=0)
        self._hull_radius = float(np.max(np.linalg.norm(hull.vertices - self._hull_centre, axis=1)))
        self._T_obj_shape = np.zeros((len(shapes), 4, 4))
        finger_links = {name for f in self.hand.fingers for name in f.link_names}
        self.is_finger_shape = np.array([s.link in finger_links for s in shapes])
        self.finger_shapes = {f.name: np.array([s.link in f.link_names for s in shapes]) for f in self.hand.fingers}
        self._self_pairs = self._self_check_pairs(robot, shapes)

    def _self_check_pairs(self, robot, shapes) -> list[tuple[int, int]]:
        """Shape pairs worth checking for self-collision.

        Skipped: shapes of one link, links joined by a joint, and pairs already touching in the
        open pre-shape (built to touch, like a knuckle resting in the palm).
        """
        pairs = []
        for i, j in itertools.combinations(range(len(shapes)), 2):
            a, b = shapes[i].link, shapes[j].link
            if a != b and frozenset((a, b)) not in robot.adjacent_links:
                pairs.append((i, j))
        self.place(self.hand.preshapes["open"], np.eye(4))
        return [(i, j) for i, j in pairs if not self._collide(self._shapes[i], self._shapes[j])]

    def place(self, u: np.ndarray, T_obj_palm: np.ndarray) -> None:
        """Pose every hand shape for hand coordinates ``u`` (n_actuated,) and palm pose (4, 4)."""
        T_obj_shape = T_obj_palm @ self._palm_shapes(np.asarray(u, float))
        self._T_obj_shape = T_obj_shape
        for obj, T in zip(self._shapes, T_obj_shape):
            obj.setRotation(T[:3, :3])  # as setTransform(fcl_transform(T)), without building a Transform
            obj.setTranslation(T[:3, 3])

    def _palm_shapes(self, u: np.ndarray) -> np.ndarray:
        """(k, 4, 4) shape poses in the palm frame at u; the last u is remembered, because the
        approach moves the palm many times at one pre-shape."""
        if self._cached_u is None or not np.array_equal(u, self._cached_u):
            T_palm_link = self.hand.link_transforms(u, np.eye(4))
            self._cached_u, self._cached_T = u.copy(), T_palm_link[self._shape_row] @ self._T_link_shape
        return self._cached_T

    def distance_lower_bound(self) -> float:
        """A lower bound [m] on :meth:`distance` (to fcl's GJK tolerance, ~1e-6 m): the distance of
        the placed hand to the object's convex hull (cheap, convex against convex), which contains
        the object."""
        centres = self._sphere_centres()
        gaps = np.linalg.norm(centres - self._hull_centre, axis=1) - self._sphere_radius - self._hull_radius
        request = fcl.DistanceRequest()
        return _nearest(gaps, lambda k: fcl.distance(self._shapes[k], self._hull, request, fcl.DistanceResult()))

    def _sphere_centres(self) -> np.ndarray:
        """(k, 3) the placed shapes' bounding-sphere centres, object frame [m]."""
        T = self._T_obj_shape
        return np.einsum("kij,kj->ki", T[:, :3, :3], self._sphere_centre) + T[:, :3, 3]

    def distance(self, which: np.ndarray | None = None) -> float:
        """Smallest distance [m] between the placed hand (or the shapes selected by the bool mask
        ``which``) and the object; 0 when they touch.

        Shapes are visited in order of their hull distance, a lower bound, and the visit stops
        once that bound exceeds the best exact (BVH) distance found.
        """
        bounds = self._hull_distances(which)
        rows = np.flatnonzero(np.ones(len(self._shapes), bool) if which is None else which)
        request = fcl.DistanceRequest()
        best = np.inf
        for k in np.argsort(bounds, kind="stable"):
            if bounds[k] >= best:
                break
            d = fcl.distance(self._shapes[rows[k]], self._object, request, fcl.DistanceResult())
            if d <= 0:
                return 0.0
            best = min(best, d)
        return float(best)

    def _hull_distances(self, which: np.ndarray | None) -> np.ndarray:
        request = fcl.DistanceRequest()
        return np.array([
            max(fcl.distance(obj, self._hull, request, fcl.DistanceResult()), 0.0)
            for k, obj in enumerate(self._shapes)
            if which is None or which[k]
        ])

    def separation(self, link: str) -> tuple[np.ndarray, np.ndarray, float] | None:
        """Nearest points of the placed ``link`` and the object: (p_link (3,), p_object (3,), gap [m]),
        None when they touch. The unit vector p_link -> p_object is the contact normal a finger
        pushing from there would have, for face, edge and vertex contacts alike."""
        request = fcl.DistanceRequest(enable_nearest_points=True)
        best = None
        for k in np.flatnonzero(self._shape_link == link):
            result = fcl.DistanceResult()
            d = fcl.distance(self._shapes[k], self._object, request, result)
            if d <= 0:
                return None
            if best is None or d < best[0]:
                best = (float(d), k, result)
        if best is None:
            return None
        d, k, result = best
        p_link, p_object = shape_object_points(self._shapes[k], self._object, result, d)
        return p_link, p_object, d

    def touching(self, which: np.ndarray | None = None) -> bool:
        """Whether any placed hand shape (or any selected by the bool mask ``which``) hits the object."""
        for k, obj in enumerate(self._shapes):
            if (which is None or which[k]) and self._collide(obj, self._object):
                return True
        return False

    def support_distance(self) -> float:
        """Smallest distance [m] between the placed hand and the support (inf without one; 0 touching)."""
        if self._support is None:
            return np.inf
        (box,) = self.support_obstacles
        # the support lies below its plane: a shape is at least its sphere's height above it away
        gaps = self._support.height(self._sphere_centres()) - self._sphere_radius
        request = fcl.DistanceRequest()
        return _nearest(gaps, lambda k: fcl.distance(self._shapes[k], box, request, fcl.DistanceResult()))

    def touching_support(self) -> bool:
        """Whether any placed hand shape reaches into the support (below its plane)."""
        return any(self._collide(obj, box) for box in self.support_obstacles for obj in self._shapes)

    def self_collision(self) -> bool:
        """Whether two placed hand shapes that may not touch do."""
        return any(self._collide(self._shapes[i], self._shapes[j]) for i, j in self._self_pairs)

    @staticmethod
    def _collide(a: fcl.CollisionObject, b: fcl.CollisionObject) -> bool:
        return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0


# A shape whose lower bound exceeds the nearest distance found by this much [m] is not asked: it
# cannot be nearer (fcl's distances hold to ~1e-6 m), so the smallest distance is the one asking
# every shape would give, to the bit.
_SKIP_MARGIN_M = 1e-3


def _nearest(lower: np.ndarray, distance) -> float:
    """min over k of max(distance(k), 0) [m] (inf for no k), given lower bounds ``lower`` (k,) [m]
    on the distances: shapes are asked in the order of their bounds until a bound exceeds the
    smallest distance found by ``_SKIP_MARGIN_M``."""
    best = np.inf
    for k in np.argsort(lower, kind="stable").tolist():
        if lower[k] >= best + _SKIP_MARGIN_M:
            break
        best = min(best, max(distance(k), 0.0))
    return float(best)


def support_box(support: SupportPlane) -> fcl.CollisionObject:
    """The support as an fcl box (side 2 x SUPPORT_HALF_SIZE_M) whose top face lies in the plane,
    centred under the plane's point nearest the origin, in the plane's frame."""
    T = np.eye(4)
    T[:3, :3] = support.rotation()
    T[:3, 3] = support.point - SUPPORT_HALF_SIZE_M * support.normal
    side = 2.0 * SUPPORT_HALF_SIZE_M
    return fcl.CollisionObject(fcl.Box(side, side, side), fcl_transform(T))
