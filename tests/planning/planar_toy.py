"""A planar toy problem for the planners: a 3-link arm with a 2-jaw hand, circle obstacles, a disc.

The arm moves in the world xy plane (z = 0) from a base at the origin. Coordinates x = (q1, q2, q3,
u): three revolute joints (rad) and the jaw opening u in [0, 1] (ignored by collision). Links are
segments; the palm is a segment across the end of the last link; the tcp (grasp centre) sits
``TCP_OFFSET`` ahead of the palm, its z axis along the last link. Collision = a link or the palm
within ``MARGIN`` of an obstacle circle or of the target disc.

Closing the toy hand: the jaws close along the tcp y axis on a line ``REACH`` ahead of the tcp;
a grasp has two contacts where that line crosses the disc, in force closure when the line lies in
both friction cones (angle to the inward normals at most atan(mu)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspplan.planning.problem import GraspOutcome, GraspProblem

LINKS = (0.5, 0.4, 0.3)
TCP_OFFSET = 0.04
PALM_HALF_WIDTH = 0.04
REACH = 0.045
MARGIN = 0.005


class PlanarArm:
    coordinate_names = ("q1", "q2", "q3", "u")
    lower = np.array([-math.pi, -2.6, -2.6, 0.0])
    upper = np.array([math.pi, 2.6, 2.6, 1.0])
    n_arm = 3
    joint_names = coordinate_names

    def full_q(self, x):
        return np.asarray(x, dtype=float).copy()

    def joints(self, x) -> np.ndarray:
        """Joint positions and the flange, shape (4, 3)."""
        angles = np.cumsum(x[:3])
        points = [np.zeros(3)]
        for length, angle in zip(LINKS, angles):
            points.append(points[-1] + length * np.array([math.cos(angle), math.sin(angle), 0.0]))
        return np.array(points)

    def tcp_pose(self, x):
        theta = float(np.sum(x[:3]))
        c, s = math.cos(theta), math.sin(theta)
        T = np.eye(4)
        T[:3, 0] = (0.0, 0.0, 1.0)
        T[:3, 1] = (s, -c, 0.0)
        T[:3, 2] = (c, s, 0.0)
        T[:3, 3] = self.joints(x)[-1] + TCP_OFFSET * T[:3, 2]
        return T

    def tcp_jacobian(self, x):
        p = self.tcp_pose(x)[:3, 3]
        J = np.zeros((6, 3))
        for i, joint in enumerate(self.joints(x)[:3]):
            J[:3, i] = np.cross([0.0, 0.0, 1.0], p - joint)
            J[5, i] = 1.0
        return J

    def segments(self, x) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
        """Links and the palm as segments in the plane: start and end points, 4 each."""
        points, angle = [(0.0, 0.0)], 0.0
        for length, q in zip(LINKS, x[:3]):
            angle += q
            px, py = points[-1]
            points.append((px + length * math.cos(angle), py + length * math.sin(angle)))
        (fx, fy), yx, yy = points[-1], math.sin(angle), -math.cos(angle)  # (yx, yy): tcp y axis
        starts = points[:3] + [(fx - PALM_HALF_WIDTH * yx, fy - PALM_HALF_WIDTH * yy)]
        ends = points[1:] + [(fx + PALM_HALF_WIDTH * yx, fy + PALM_HALF_WIDTH * yy)]
        return starts, ends


@dataclass(frozen=True)
class Disc:
    center: np.ndarray
    radius: float

    def closest_point(self, p_world):
        d = p_world - self.center
        return self.center + self.radius * d / np.linalg.norm(d)


def make_validity(arm: PlanarArm, circles: list[tuple[np.ndarray, float]]):
    """Collision test of the links and palm against circles; plain floats, as it runs very often."""
    discs = [(float(c[0]), float(c[1]), float(r) + MARGIN) for c, r in circles]

    def is_valid(x) -> bool:
        starts, ends = arm.segments(x)
        for (ax, ay), (bx, by) in zip(starts, ends):
            dx, dy = bx - ax, by - ay
            length2 = dx * dx + dy * dy
            for cx, cy, limit in discs:
                t = min(1.0, max(0.0, ((cx - ax) * dx + (cy - ay) * dy) / length2))
                ex, ey = ax + t * dx - cx, ay + t * dy - cy
                if ex * ex + ey * ey < limit * limit:
                    return False
        return True

    return is_valid


@dataclass
class JawEvaluator:
    arm: PlanarArm
    disc: Disc
    mu: float = 0.5
    required_contacts: int = 2

    def close_and_score(self, x):
        T = self.arm.tcp_pose(x)
        y, z = T[:3, 1], T[:3, 2]
        line_point = T[:3, 3] + REACH * z
        offset = line_point - self.disc.center
        along = float(np.dot(offset, y))
        perp = offset - along * y
        h2 = self.disc.radius**2 - float(np.dot(perp, perp))
        x_closed = np.array(x, dtype=float)
        if h2 <= 0:
            x_closed[3] = 0.0
            return GraspOutcome(x_closed=x_closed, n_contacts=0, force_closure=False, epsilon=0.0, score=0.0)
        h = math.sqrt(h2)
        contacts = [self.disc.center + perp + s * h * y for s in (-1.0, 1.0)]
        normals = [(self.disc.center - c) / self.disc.radius for c in contacts]
        # Jaw j pushes along +y (contact 0) or -y (contact 1): angle between push and inward normal.
        angles = [math.acos(np.clip(np.dot(n, s * y), -1.0, 1.0)) for n, s in zip(normals, (1.0, -1.0))]
        half_angle = math.atan(self.mu)
        worst = max(angles)
        closure = worst <= half_angle
        epsilon = (half_angle - worst) / half_angle if closure else 0.0
        x_closed[3] = 1.0 - min(1.0, 2 * h / 0.2)  # jaws stop at the chord
        return GraspOutcome(x_closed=x_closed, n_contacts=2, force_closure=closure, epsilon=epsilon,
                            score=epsilon, scores={"quality": epsilon})


START = np.array([-1.2, 0.6, 0.4, 1.0])
TARGET = Disc(center=np.array([0.55, 0.55, 0.0]), radius=0.06)
OBSTACLES = [(np.array([0.35, 0.3, 0.0]), 0.07), (np.array([0.85, 0.45, 0.0]), 0.07)]


def make_problem(start=START, obstacles=OBSTACLES, target: Disc = TARGET, *, lift: bool = True) -> GraspProblem:
    arm = PlanarArm()
    is_valid = make_validity(arm, list(obstacles) + [(target.center, target.radius)])
    held = make_validity(arm, list(obstacles))  # the toy ignores the held disc itself
    return GraspProblem(model=arm, is_valid=is_valid, target=target, evaluator=JawEvaluator(arm, target),
                        x_start=np.asarray(start, dtype=float),
                        held_validity=(lambda x_closed: held) if lift else None)


def ik(p_tcp: np.ndarray, z: np.ndarray, elbow: float) -> np.ndarray | None:
    """Arm joints putting the tcp at p_tcp with approach axis z (both in the plane), elbow = +1/-1;
    None if out of reach. Returns x with the jaws open (u = 1)."""
    theta = math.atan2(z[1], z[0])
    wrist = p_tcp[:2] - (LINKS[2] + TCP_OFFSET) * np.array([math.cos(theta), math.sin(theta)])
    d2 = float(wrist @ wrist)
    c2 = (d2 - LINKS[0] ** 2 - LINKS[1] ** 2) / (2 * LINKS[0] * LINKS[1])
    if abs(c2) > 1:
        return None
    q2 = elbow * math.acos(c2)
    q1 = math.atan2(wrist[1], wrist[0]) - math.atan2(LINKS[1] * math.sin(q2), LINKS[0] + LINKS[1] * math.cos(q2))
    q3 = (theta - q1 - q2 + math.pi) % (2 * math.pi) - math.pi
    return np.array([q1, q2, q3, 1.0])


def grasp_configurations(target: Disc = TARGET, count: int = 16) -> list[np.ndarray]:
    """IK solutions with the tcp on the disc surface facing its centre, around the disc."""
    out = []
    for phi in np.linspace(-math.pi, math.pi, count, endpoint=False):
        outward = np.array([math.cos(phi), math.sin(phi), 0.0])
        for elbow in (1.0, -1.0):
            x = ik(target.center + target.radius * outward, -outward, elbow)
            if x is not None:
                out.append(x)
    return out
