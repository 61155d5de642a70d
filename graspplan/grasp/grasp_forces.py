"""Grasp forces: contact forces that balance an external wrench with the least squeezing.

Solves the linear programme

    minimise t  over local forces f and t
    subject to  G f + w_ext = 0,
                f_n,i >= min_normal_force and f_n,i <= t    for every contact i,
                f_i inside the linearised friction cone      (and |m_n| <= gamma f_n for soft fingers)

with scipy's HiGHS (``scipy.optimize.linprog(method="highs")``). In 3D the Coulomb cone
``|f_t| <= mu f_n`` is replaced by the polyhedral cone through the same ``cone_edges`` edges as the
primitive wrenches, which is *inscribed* in the true cone: every force returned satisfies the true
cone. Since that polyhedral cone contains the true cone of friction ``mu cos(pi / cone_edges)``, the
largest normal force found lies between the true optimum for ``mu`` and the one for
``mu cos(pi / cone_edges)``. In 2D the cone ``|f_t| <= mu f_n`` is exact.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from graspplan.errors import InputError, SolverError
from graspplan.grasp.contact import Contact, check_contacts
from graspplan.grasp.grasp_matrix import component_slices, grasp_matrix_in_frame
from graspplan.grasp.wrench_frame import WrenchFrame
from graspplan.grasp.wrench_space import check_cone_edges, edge_coefficients

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class GraspForces:
    """Result of the grasp-force LP.

    Attributes:
        feasible: whether forces inside the (linearised) cones balance the external wrench.
        forces: per contact, the local force ``(f_n, f_t1[, f_t2][, m_n])`` in newtons (newton-metres
            for ``m_n``); empty when infeasible.
        max_normal_force: the largest normal force, newtons; NaN when infeasible.
    """

    feasible: bool
    forces: tuple[np.ndarray, ...]
    max_normal_force: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``{feasible, forces, max_normal_force}`` with null forces and force when infeasible."""
        if not self.feasible:
            return {"feasible": False, "forces": None, "max_normal_force": None}
        return {
            "feasible": True,
            "forces": [(f + 0.0).tolist() for f in self.forces],  # + 0.0 turns -0.0 into 0.0
            "max_normal_force": self.max_normal_force,
        }


def check_min_normal_force(value: Any) -> float:
    """Return ``value`` as a finite float >= 0 in newtons, or raise InputError (field ``min_normal_force``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise InputError(f"must be a number >= 0 in newtons (got {value!r})", field="min_normal_force")
    number = float(value)
    if not np.isfinite(number) or number < 0.0:
        raise InputError(f"must be a finite number >= 0 in newtons (got {number!r})", field="min_normal_force")
    return number


def cone_rows(contact: Contact, cone_edges: int) -> np.ndarray:
    """Rows ``a`` with ``a . f_i <= 0`` describing contact ``i``'s linearised cone, local coordinates
    (the inscribed polyhedral cone of the module docstring; shape (r, contact.components))."""
    mu = contact.friction
    rows = []
    if contact.model != "frictionless":
        if contact.dimension == 2:
            facets, inset = edge_coefficients(2, cone_edges), 1.0
        else:
            # facet k lies between edges k and k+1: outward direction halfway, at mu cos(pi/m)
            half = np.pi / cone_edges
            angles = 2.0 * np.pi * np.arange(cone_edges) / cone_edges + half
            facets, inset = np.column_stack([np.cos(angles), np.sin(angles)]), np.cos(half)
        for facet in facets:
            rows.append([-mu * inset, *facet] + ([0.0] if contact.model == "soft_finger" else []))
    if contact.model == "soft_finger":
        gamma = contact.torsional_friction
        rows.append([-gamma, 0.0, 0.0, 1.0])
        rows.append([-gamma, 0.0, 0.0, -1.0])
    return np.array(rows).reshape(-1, contact.components)


def grasp_forces_in_frame(
    contacts: Sequence[Contact], frame: WrenchFrame, external_wrench: np.ndarray, min_normal_force: float,
    cone_edges: int,
) -> GraspForces:
    """Grasp forces for already checked inputs; ``external_wrench`` already scaled (see :func:`grasp_forces`)."""
    G = grasp_matrix_in_frame(contacts, frame)
    slices = component_slices(contacts)
    m = G.shape[1]
    normal_columns = [s.start for s in slices]
    # variables: f (m local components), then t (the largest normal force)
    blocks = []
    for contact, part in zip(contacts, slices):
        rows = cone_rows(contact, cone_edges)
        block = np.zeros((rows.shape[0], m + 1))
        block[:, part] = rows
        blocks.append(block)
    bound_t = np.zeros((len(contacts), m + 1))
    bound_t[np.arange(len(contacts)), normal_columns] = 1.0
    bound_t[:, -1] = -1.0
    blocks.append(bound_t)
    A_ub = np.vstack(blocks)
    bounds = [(None, None)] * (m + 1)
    for column in normal_columns:
        bounds[column] = (min_normal_force, None)
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    result = linprog(
        cost, A_ub=A_ub, b_ub=np.zeros(A_ub.shape[0]), A_eq=np.column_stack([G, np.zeros(G.shape[0])]),
        b_eq=-external_wrench, bounds=bounds, method="highs",
    )
    if result.status == 2:
        log.debug("grasp forces infeasible: %s", result.message)
        return GraspForces(feasible=False, forces=(), max_normal_force=float("nan"))
    if result.status != 0:
        raise SolverError(f"grasp-force LP failed: {result.message}")
    forces = tuple(result.x[part] + 0.0 for part in slices)
    return GraspForces(feasible=True, forces=forces, max_normal_force=float(result.x[-1]))


def grasp_forces(
    contacts: Sequence[Contact], external_wrench: Any, min_normal_force: Any = 0.0, center_of_mass: Any = None,
    torque_scale: Any = None, cone_edges: int = 8,
) -> GraspForces:
    """Contact forces balancing ``external_wrench`` with the smallest largest normal force.

    Args:
        contacts: the grasp's contacts.
        external_wrench: wrench acting on the object from outside, ``(f [N], m [N m])``, length 3
            (planar) or 6; moments about the centre of mass. The contacts apply ``-external_wrench``.
        min_normal_force: lower bound on every normal force, newtons (> 0 forces a squeeze).
        center_of_mass, torque_scale: as for :func:`~graspplan.grasp.grasp_matrix.grasp_matrix`
            (the torque scale does not change the physical answer).
        cone_edges: edges of the inscribed polyhedral cone in 3D.

    Returns:
        a :class:`GraspForces`, ``feasible=False`` when no forces inside the cones balance the wrench.

    Raises:
        InputError, ContactError: invalid input. SolverError: HiGHS failed for another reason.
    """
    contacts = check_contacts(contacts)
    frame = WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale)
    return grasp_forces_in_frame(
        contacts, frame, frame.scale_wrench(external_wrench), check_min_normal_force(min_normal_force),
        check_cone_edges(cone_edges),
    )
