"""Grasps and independent reference computations shared by the grasp tests."""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial.transform import Rotation

from graspplan.grasp import Contact


def pair_3d(model_a: str, model_b: str, mu: float = 0.5, gamma: float = 0.01, half: float = 0.05) -> list[Contact]:
    """Two fingers on opposite sides of an object along x."""

    def make(position, normal, model):
        return Contact(
            position=position, normal=normal, model=model, friction=0.0 if model == "frictionless" else mu,
            torsional_friction=gamma if model == "soft_finger" else 0.0,
        )

    return [make([half, 0, 0], [-1, 0, 0], model_a), make([-half, 0, 0], [1, 0, 0], model_b)]


def planar_pair(mu: float = 0.5, half: float = 0.05) -> list[Contact]:
    """Two planar fingers with friction squeezing from opposite sides along x."""
    return [
        Contact(position=[half, 0], normal=[-1, 0], model="point_friction", friction=mu),
        Contact(position=[-half, 0], normal=[1, 0], model="point_friction", friction=mu),
    ]


def sphere_grasp(rng: np.random.Generator, count: int, mu: float, radius: float = 0.05) -> list[Contact]:
    """``count`` hard fingers at random points of a sphere, pushing towards its centre."""
    points = rng.normal(size=(count, 3))
    points *= radius / np.linalg.norm(points, axis=1, keepdims=True)
    return [Contact(position=p, normal=-p, model="point_friction", friction=mu) for p in points]


def planar_grasp(rng: np.random.Generator, count: int, mu: float, radius: float = 0.05) -> list[Contact]:
    """``count`` planar fingers on a circle, normals tilted randomly off the radial direction."""
    angles = rng.uniform(0, 2 * np.pi, count)
    points = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    tilt = rng.uniform(-0.6, 0.6, count)
    normals = -np.column_stack([np.cos(angles + tilt), np.sin(angles + tilt)])
    return [Contact(position=p, normal=n, model="point_friction", friction=mu) for p, n in zip(points, normals)]


def box_contacts(rng: np.random.Generator, count: int, dimension: int, half: float = 0.05) -> list[Contact]:
    """``count`` frictionless contacts at random points of the faces of a square or cube."""
    contacts = []
    for _ in range(count):
        axis = rng.integers(dimension)
        side = rng.choice([-1.0, 1.0])
        position = rng.uniform(-half, half, dimension)
        position[axis] = side * half
        normal = np.zeros(dimension)
        normal[axis] = -side
        contacts.append(Contact(position=position, normal=normal, model="frictionless"))
    return contacts


def random_rotation(rng: np.random.Generator, dimension: int) -> np.ndarray:
    """A random proper rotation matrix, shape (dimension, dimension)."""
    if dimension == 2:
        angle = rng.uniform(0, 2 * np.pi)
        return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return Rotation.random(random_state=rng).as_matrix()


def moved(contacts: list[Contact], R: np.ndarray, t: np.ndarray, scale: float = 1.0) -> list[Contact]:
    """The contacts rotated by ``R``, scaled by ``scale`` and translated by ``t``."""
    return [
        Contact(position=scale * R @ c.position + t, normal=R @ c.normal, model=c.model, friction=c.friction,
                torsional_friction=scale * c.torsional_friction)
        for c in contacts
    ]


def with_friction(contacts: list[Contact], friction) -> list[Contact]:
    """The contacts with friction set to ``friction`` (a number, or one per contact)."""
    values = np.broadcast_to(np.asarray(friction, dtype=float), (len(contacts),))
    return [Contact(position=c.position, normal=c.normal, model=c.model, friction=float(mu),
                    torsional_friction=c.torsional_friction) for c, mu in zip(contacts, values)]


def brute_force_epsilon(points: np.ndarray) -> float:
    """Distance from the origin to the nearest facet of conv(points) for 3D points, by enumeration.

    Every triple of points spans a plane; it carries a facet when all points lie on one side. The
    origin must be strictly inside, otherwise 0. Independent of qhull.
    """
    nearest = np.inf
    for i, j, k in itertools.combinations(range(len(points)), 3):
        normal = np.cross(points[j] - points[i], points[k] - points[i])
        length = np.linalg.norm(normal)
        if length < 1e-12:
            continue
        normal /= length
        side = (points - points[i]) @ normal
        if np.all(side <= 1e-12) or np.all(side >= -1e-12):
            if np.all(side >= -1e-12):
                normal = -normal
            distance = float(normal @ points[i])  # origin-to-plane distance, positive if origin inside
            nearest = min(nearest, distance)
    return max(nearest, 0.0) if np.isfinite(nearest) else 0.0
