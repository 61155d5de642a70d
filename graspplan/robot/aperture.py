"""How wide an object a hand can take in a pre-shape, measured on the hand model.

The aperture of a pre-shape is the diameter of the widest sphere that fits inside the open hand and
that the hand, closing from that pre-shape, holds: its contacts, with a friction coefficient of
0.5, can push the sphere in every direction (their friction cones positively span the forces on
its centre), so it is held across its width and not merely touched at its rim. The sphere's
centre is searched on the tcp's approach axis, from the palm side of the tcp to beyond it: at each centre the largest free sphere touches the nearest hand link (fcl
distance from the centre to every hand collision shape at the pre-shape), and a sphere slightly
smaller than that is closed on with :meth:`graspplan.robot.Hand.close_until_contact`. The answer
comes from the hand's collision geometry, pre-shapes and closing directions alone, so a new hand
gets its apertures without a number written by hand: the Panda gripper open measures its 8 cm jaw
opening, the three-finger hand with straight fingers about 9 cm.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import fcl
import numpy as np
import trimesh

from graspplan.robot.geometry import fcl_geometry, fcl_transform

# Sphere centres tried along the tcp's approach axis, from this far behind the tcp (towards the
# palm) to this far beyond it [m], in _AXIS_SAMPLES steps.
_AXIS_RANGE_M = (-0.06, 0.08)
_AXIS_SAMPLES = 15
# The sphere closed on is this fraction of the largest free one (it must not touch before closing).
_FIT = 0.97
_FRICTION = 0.5  # a modest coefficient: the sphere must be held across its width, not pinched at its rim
_CONE_EDGES = 8


@dataclass(frozen=True)
class Aperture:
    """The widest sphere a pre-shape holds.

    Attributes:
        preshape: the pre-shape's name.
        width_m: the sphere's diameter [m]; 0 when no sphere is held between two fingers.
        offset_m: where its centre lies on the tcp's approach axis, from the tcp [m] (positive:
            beyond the tcp, away from the palm).
        fingers: the number of fingers that touch it after closing (0 when none holds it).
    """

    preshape: str
    width_m: float
    offset_m: float
    fingers: int


def _hand_objects(robot, u: np.ndarray) -> list[fcl.CollisionObject]:
    """fcl objects of the hand's collision shapes with the palm at the origin and hand coordinates u."""
    hand = robot.hand
    T_palm_links = hand.link_transforms(u, np.eye(4))
    row = {name: i for i, name in enumerate(hand.link_names)}
    return [fcl.CollisionObject(fcl_geometry(s), fcl_transform(T_palm_links[row[s.link]] @ s.T_link_shape))
            for s in robot.collision_shapes if s.link in row]


def _free_radius(objects: list[fcl.CollisionObject], p: np.ndarray) -> float:
    """Distance [m] from point p (3,) to the nearest of the hand's shapes (0 inside one)."""
    point = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(p))
    request = fcl.DistanceRequest()
    return max(0.0, min(fcl.distance(point, o, request, fcl.DistanceResult()) for o in objects))


def _holds(contacts) -> bool:
    """Whether the contacts' friction cones positively span the forces on a sphere (every normal of
    a sphere passes through its centre, so forces alone decide)."""
    from graspplan.grasp.closure import is_force_closure
    from graspplan.grasp.contact import Contact
    from graspplan.grasp.wrench_space import cone_edge_forces

    if len(contacts) < 2:
        return False
    cones = [Contact(position=c.position, normal=c.normal, model="point_friction", friction=_FRICTION)
             for c in contacts]
    return is_force_closure(cone_edge_forces(cones, _CONE_EDGES).reshape(-1, 3))


def hand_aperture(robot, preshape: str) -> Aperture:
    """The aperture of one of the hand's pre-shapes (see the module docstring).

    Args:
        robot: a :class:`graspplan.robot.RobotModel` with a hand.
        preshape: a name of ``robot.hand.preshapes``.
    """
    from graspplan.errors import RobotError

    hand = robot.hand
    if preshape not in hand.preshapes:
        raise RobotError(f"unknown pre-shape {preshape!r}; pre-shapes: {', '.join(hand.preshapes)}",
                         field="preshape")
    u = np.asarray(hand.preshapes[preshape], dtype=float)
    objects = _hand_objects(robot, u)
    T_palm_tcp = np.asarray(hand.T_palm_tcp, dtype=float)
    best = Aperture(preshape, 0.0, 0.0, 0)
    for offset in np.linspace(*_AXIS_RANGE_M, _AXIS_SAMPLES):
        p = T_palm_tcp[:3, 3] + offset * T_palm_tcp[:3, 2]
        radius = _FIT * _free_radius(objects, p)
        if 2.0 * radius <= best.width_m:
            continue
        T_palm_sphere = np.eye(4)
        T_palm_sphere[:3, 3] = p
        closing = hand.close_until_contact(np.eye(4), u, trimesh.creation.icosphere(3, radius), T_palm_sphere)
        if _holds(closing.contacts):
            best = Aperture(preshape, 2.0 * radius, float(offset), len({c.finger for c in closing.contacts}))
    return best


@functools.lru_cache(maxsize=16)
def hand_apertures(robot) -> dict[str, Aperture]:
    """Every pre-shape's aperture, by pre-shape name (computed once per robot model)."""
    return {name: hand_aperture(robot, name) for name in robot.hand.preshapes}


def widest_aperture(robot) -> Aperture:
    """The pre-shape with the largest aperture (the first in spec order on ties)."""
    return max(hand_apertures(robot).values(), key=lambda a: a.width_m)
