"""Primitive wrenches: the extreme wrenches each contact can apply with a unit normal force.

The L1 grasp wrench space is the convex hull of all primitive wrenches (total normal force at most
one); force closure and the Ferrari-Canny epsilon are decided on these points.

A friction cone is replaced by ``cone_edges`` edges ``f = n + mu (cos a t1 + sin a t2)``,
``a = 2 pi k / cone_edges``, as GraspIt! builds them: every edge makes the angle ``atan(mu)`` with
the normal, so the polyhedral cone is inscribed in the true one. In 2D the cone is exact, with the
two edges ``n +- mu t``. A soft finger adds torsion ``+-gamma`` to each edge (the extreme rays of
cone x torsion interval). A contact with ``mu = 0`` has the single primitive ``n``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from graspplan.errors import InputError
from graspplan.grasp.contact import Contact, check_contacts, tangent_bases
from graspplan.grasp.wrench_frame import WrenchFrame


def check_cone_edges(cone_edges: Any) -> int:
    """Return ``cone_edges`` as an int >= 3, or raise InputError (field ``cone_edges``)."""
    if isinstance(cone_edges, bool) or not isinstance(cone_edges, (int, np.integer)) or cone_edges < 3:
        raise InputError(f"must be an integer >= 3 (got {cone_edges!r})", field="cone_edges")
    return int(cone_edges)


def edge_coefficients(dimension: int, cone_edges: int) -> np.ndarray:
    """Tangential coefficients of the unit cone edges, shape (edges, dimension - 1).

    Row ``k`` holds ``(cos a_k, sin a_k)`` in 3D; in 2D the rows are ``(1,)`` and ``(-1,)``.
    """
    if dimension == 2:
        return np.array([[1.0], [-1.0]])
    angles = 2.0 * np.pi * np.arange(cone_edges) / cone_edges
    return np.column_stack([np.cos(angles), np.sin(angles)])


def cone_edge_forces(contacts: Sequence[Contact], cone_edges: int) -> np.ndarray:
    """Edge forces of every contact's friction cone, unit normal component.

    Returns:
        shape (contacts, edges, dim): ``n + mu * (tangential edge direction)``; for ``mu = 0`` all
        edges equal ``n``.
    """
    normals = np.array([c.normal for c in contacts])
    friction = np.array([c.friction for c in contacts])
    coefficients = edge_coefficients(normals.shape[1], cone_edges)
    tangential = np.einsum("ej,cjd->ced", coefficients, tangent_bases(normals))
    return normals[:, None, :] + friction[:, None, None] * tangential


def primitive_wrench_groups_in_frame(
    contacts: Sequence[Contact], frame: WrenchFrame, cone_edges: int
) -> tuple[np.ndarray, ...]:
    """Primitive wrenches per contact for already checked inputs (see :func:`primitive_wrench_groups`)."""
    edges = cone_edge_forces(contacts, cone_edges)
    count, per_contact, dim = edges.shape
    points = np.repeat(np.array([c.position for c in contacts]), per_contact, axis=0)
    wrenches = frame.force_wrenches(points, edges.reshape(count * per_contact, dim)).reshape(count, per_contact, -1)
    groups = []
    for contact, contact_wrenches in zip(contacts, wrenches):
        if contact.friction == 0.0:
            contact_wrenches = contact_wrenches[:1]
        if contact.model == "soft_finger" and contact.torsional_friction > 0.0:
            axes = np.broadcast_to(contact.normal, (len(contact_wrenches), 3))
            torsion = frame.moment_wrenches(axes, np.full(len(contact_wrenches), contact.torsional_friction))
            contact_wrenches = np.vstack([contact_wrenches + torsion, contact_wrenches - torsion])
        groups.append(contact_wrenches)
    return tuple(groups)


def primitive_wrench_groups(
    contacts: Sequence[Contact], center_of_mass: Any = None, torque_scale: Any = None, cone_edges: int = 8
) -> tuple[np.ndarray, ...]:
    """Primitive wrenches of each contact (the input of the L-infinity wrench space).

    Args:
        contacts, center_of_mass, torque_scale: as for :func:`~graspplan.grasp.grasp_matrix.grasp_matrix`.
        cone_edges: edges per 3D friction cone, >= 3 (ignored in 2D, where cones are exact).

    Returns:
        one array per contact, shape (k_i, wrench dimension), rows ``(f, (p - c) x f / L)``.
    """
    contacts = check_contacts(contacts)
    frame = WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale)
    return primitive_wrench_groups_in_frame(contacts, frame, check_cone_edges(cone_edges))


def primitive_wrenches(
    contacts: Sequence[Contact], center_of_mass: Any = None, torque_scale: Any = None, cone_edges: int = 8
) -> np.ndarray:
    """All primitive wrenches of a grasp, the points whose convex hull is the L1 grasp wrench space.

    Same arguments as :func:`primitive_wrench_groups`.

    Returns:
        shape (N, wrench dimension), one wrench per row, contact after contact.
    """
    return np.vstack(primitive_wrench_groups(contacts, center_of_mass, torque_scale, cone_edges))
