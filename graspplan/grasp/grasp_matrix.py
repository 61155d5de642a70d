"""The grasp matrix G: local contact forces to the object wrench.

``G`` has one row per wrench component (3 planar, 6 spatial; moments divided by the torque scale,
see :mod:`graspplan.grasp.wrench_frame`) and one column per local contact force component, contact
after contact, each contact's columns ordered ``(f_n, f_t1[, f_t2][, m_n])`` along ``(n, t1, t2)``
from :func:`~graspplan.grasp.contact.tangent_bases`. The wrench the contacts apply is ``G f``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from graspplan.grasp.contact import Contact, check_contacts, tangent_bases
from graspplan.grasp.wrench_frame import WrenchFrame
from graspplan.tolerances import TOL


def component_slices(contacts: Sequence[Contact]) -> tuple[slice, ...]:
    """Slice of each contact's components in the stacked local force vector (length sum of components)."""
    slices = []
    start = 0
    for contact in contacts:
        slices.append(slice(start, start + contact.components))
        start += contact.components
    return tuple(slices)


def grasp_matrix_in_frame(contacts: Sequence[Contact], frame: WrenchFrame) -> np.ndarray:
    """Grasp matrix of already checked ``contacts`` in ``frame`` (see :func:`grasp_matrix`).

    Returns:
        shape (wrench dimension, total components).
    """
    normals = np.array([c.normal for c in contacts])
    tangents = tangent_bases(normals)
    points, directions, torsion_axes, force_columns, torsion_columns = [], [], [], [], []
    column = 0
    for contact, normal, contact_tangents in zip(contacts, normals, tangents):
        used = [normal] if contact.model == "frictionless" else [normal, *contact_tangents]
        points.extend([contact.position] * len(used))
        directions.extend(used)
        force_columns.extend(range(column, column + len(used)))
        column += len(used)
        if contact.model == "soft_finger":
            torsion_axes.append(normal)
            torsion_columns.append(column)
            column += 1
    G = np.empty((frame.dimension, column))
    G[:, force_columns] = frame.force_wrenches(np.array(points), np.array(directions)).T
    if torsion_columns:
        axes = np.array(torsion_axes)
        G[:, torsion_columns] = frame.moment_wrenches(axes, np.ones(len(axes))).T
    return G


def grasp_matrix(contacts: Sequence[Contact], center_of_mass: Any = None, torque_scale: Any = None) -> np.ndarray:
    """Grasp matrix mapping stacked local contact forces to the (scaled) object wrench.

    Args:
        contacts: the grasp's contacts (all 2D or all 3D).
        center_of_mass: point moments are taken about, metres; default the origin.
        torque_scale: metres the moments are divided by; default the largest contact distance
            from the centre of mass.

    Returns:
        ``G``, shape (3 or 6, total components): column ``j`` is the wrench of a unit force (or
        unit torsional moment) along local component ``j``.

    Raises:
        ContactError, InputError: for invalid contacts or parameters.
    """
    contacts = check_contacts(contacts)
    return grasp_matrix_in_frame(contacts, WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale))


def numerical_rank(singular_values: np.ndarray) -> int:
    """Number of singular values above ``TOL.rank`` times the largest (0 for an all-zero matrix)."""
    if singular_values.size == 0 or singular_values[0] <= TOL.zero:
        return 0
    return int(np.sum(singular_values > TOL.rank * singular_values[0]))
