"""Force closure and form closure.

A grasp is in force closure when its contacts, pushing only, can resist every external wrench: the
origin lies strictly inside the grasp wrench space, the convex hull of the primitive wrenches
``w_1 .. w_N``. That holds exactly when the ``w_i`` positively span wrench space, i.e. when

* the ``d x N`` matrix ``W = [w_1 .. w_N]`` has rank ``d`` (the wrench dimension), and
* some strictly positive ``lambda`` has ``W lambda = 0``.

Scaling ``lambda`` so its smallest entry is 1, the second condition asks whether ``W (1 + mu) = 0``
has a solution ``mu >= 0``: a non-negative least-squares problem whose optimal residual is zero
exactly when it does. This needs no hull (qhull fails on flat wrench sets and is slow in 6D) and
takes tens of microseconds. Form closure is the same test for the contacts made frictionless.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.optimize import linprog, nnls

from graspplan.errors import SolverError
from graspplan.grasp.contact import Contact, check_contacts
from graspplan.grasp.grasp_matrix import numerical_rank
from graspplan.grasp.wrench_frame import WrenchFrame
from graspplan.tolerances import TOL


def _positive_combination_lp(W: np.ndarray) -> bool:
    """LP fallback: is ``W lambda = 0`` feasible with ``lambda >= 1``?"""
    result = linprog(
        np.zeros(W.shape[1]), A_eq=W, b_eq=np.zeros(W.shape[0]), bounds=(1.0, None), method="highs"
    )
    if result.status not in (0, 2):
        raise SolverError(f"force-closure LP failed: {result.message}")
    return result.status == 0


def is_force_closure(wrenches: np.ndarray) -> bool:
    """Decide force closure from primitive wrenches (origin strictly inside their convex hull).

    Args:
        wrenches: primitive wrenches, shape (N, d), one per row (see
            :func:`~graspplan.grasp.wrench_space.primitive_wrenches`).

    Returns:
        True when the rows positively span R^d: full rank and a strictly positive combination
        summing to zero (decided by NNLS, with an LP through HiGHS if NNLS does not converge).
    """
    W = np.asarray(wrenches, dtype=np.float64).T
    dim, count = W.shape
    if count <= dim:  # d vectors never positively span R^d
        return False
    if numerical_rank(np.linalg.svd(W, compute_uv=False)) < dim:
        return False
    target = -W.sum(axis=1)
    try:
        _, residual = nnls(W, target)
    except RuntimeError:  # iteration limit: let the LP decide
        return _positive_combination_lp(W)
    return bool(residual <= TOL.closure * max(1.0, float(np.linalg.norm(target))))


def frictionless_wrenches(contacts: Sequence[Contact], frame: WrenchFrame) -> np.ndarray:
    """Wrench of a unit normal force at each contact, shape (contacts, d)."""
    return frame.force_wrenches(np.array([c.position for c in contacts]), np.array([c.normal for c in contacts]))


def is_form_closure(contacts: Sequence[Contact], center_of_mass: Any = None, torque_scale: Any = None) -> bool:
    """First-order form closure: the contacts hold the object even without friction.

    Friction and torsion of the given contacts are ignored; only positions and normals count. A
    planar object needs at least 4 contacts, a spatial one at least 7.

    Args:
        contacts, center_of_mass, torque_scale: as for :func:`~graspplan.grasp.grasp_matrix.grasp_matrix`.
    """
    contacts = check_contacts(contacts)
    frame = WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale)
    return is_force_closure(frictionless_wrenches(contacts, frame))
