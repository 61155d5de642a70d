"""Contacts: where a finger touches the object, which way it pushes and what it can transmit.

A :class:`Contact` is validated when it is built, so everything downstream trusts it. Positions and
normals are in the frame the whole grasp is given in (the hand code passes world-frame points).
The normal is the unit *inward* normal: the direction the finger pushes.

Contact models and their local force coordinates, always ordered ``(f_n, f_t1[, f_t2][, m_n])``:

=================  ====  ====  ======================================================
model              2D    3D    what the finger can apply
=================  ====  ====  ======================================================
``frictionless``   1     1     a normal force ``f_n >= 0``
``point_friction`` 2     3     plus tangential force inside the Coulomb cone ``|f_t| <= mu f_n``
``soft_finger``    --    4     plus a moment about the normal ``|m_n| <= gamma f_n``
=================  ====  ====  ======================================================
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from graspplan.errors import ContactError
from graspplan.grasp.vectors import cross_rows
from graspplan.tolerances import TOL

MODELS = ("frictionless", "point_friction", "soft_finger")
"""Names of the contact models, in order of what they can transmit."""


def _check_vector(value: Any, field: str, lengths: tuple[int, ...], *, nonzero: bool = False) -> np.ndarray:
    """Return ``value`` as a finite float64 vector of one of ``lengths``, or raise ContactError."""
    what = "- or ".join(str(n) for n in lengths)  # "3" or "2- or 3"
    expected = f"must be a {'non-zero ' if nonzero else ''}finite {what}-vector"
    try:
        vector = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ContactError(f"{expected} (got {value!r})", field=field) from None
    if vector.ndim != 1 or vector.shape[0] not in lengths or not np.all(np.isfinite(vector)):
        raise ContactError(f"{expected} (got {np.array2string(vector, precision=4)})", field=field)
    if nonzero and np.linalg.norm(vector) <= TOL.zero:
        raise ContactError(f"{expected} (got {np.array2string(vector, precision=4)})", field=field)
    return vector


def _check_coefficient(value: Any, field: str) -> float:
    """Return ``value`` as a finite float >= 0, or raise ContactError."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ContactError(f"must be a number >= 0 (got {value!r})", field=field)
    number = float(value)
    if not np.isfinite(number) or number < 0.0:
        raise ContactError(f"must be a finite number >= 0 (got {number!r})", field=field)
    return number


@dataclass(frozen=True, eq=False)
class Contact:
    """One finger contact.

    Args:
        position: contact point, shape (2,) or (3,), metres. The length decides 2D (planar) or 3D.
        normal: inward normal (direction the finger pushes), same length as ``position``;
            normalised on construction, must be non-zero and finite.
        model: one of :data:`MODELS`.
        friction: Coulomb coefficient ``mu >= 0`` (unitless); stored as 0 for ``frictionless``.
        torsional_friction: ``gamma >= 0`` in metres (``|m_n| <= gamma f_n``); stored as 0 unless
            the model is ``soft_finger`` (which needs 3D).

    Raises:
        ContactError: naming the field (``normal``, ``friction``, ...) and what was expected.
    """

    position: np.ndarray
    normal: np.ndarray
    model: str = "frictionless"
    friction: float = 0.0
    torsional_friction: float = 0.0

    def __post_init__(self) -> None:
        position = _check_vector(self.position, "position", (2, 3))
        normal = _check_vector(self.normal, "normal", (position.shape[0],), nonzero=True)
        normal = normal / np.linalg.norm(normal)
        if not isinstance(self.model, str) or self.model not in MODELS:
            raise ContactError(f"unknown model {self.model!r}; expected one of {', '.join(MODELS)}", field="model")
        friction = _check_coefficient(self.friction, "friction")
        torsional = _check_coefficient(self.torsional_friction, "torsional_friction")
        # callers pass an object's coefficients whatever the model; a model ignores what it cannot use
        if self.model == "frictionless":
            friction = 0.0
        if self.model != "soft_finger":
            torsional = 0.0
        if self.model == "soft_finger" and position.shape[0] != 3:
            raise ContactError("soft_finger needs a 3D contact (planar grasps have no torsion)", field="model")
        position.setflags(write=False)
        normal.setflags(write=False)
        # frozen dataclass: object.__setattr__ is the sanctioned way to store converted values
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "friction", friction)
        object.__setattr__(self, "torsional_friction", torsional)

    @property
    def dimension(self) -> int:
        """2 for a planar contact, 3 for a spatial one."""
        return int(self.position.shape[0])

    @property
    def components(self) -> int:
        """Number of local force components this contact transmits (columns in the grasp matrix)."""
        return component_count(self.model, self.dimension)

    def __repr__(self) -> str:
        return (
            f"Contact(position={self.position.tolist()}, normal={self.normal.tolist()}, model={self.model!r}, "
            f"friction={self.friction}, torsional_friction={self.torsional_friction})"
        )


def component_count(model: str, dimension: int) -> int:
    """Local force components of ``model`` in ``dimension`` (2 or 3): 1, 2/3, or 4."""
    if model == "frictionless":
        return 1
    if model == "point_friction":
        return dimension
    return 4


def check_contacts(contacts: Sequence[Contact]) -> tuple[Contact, ...]:
    """Validate a grasp's contact list: non-empty, all :class:`Contact`, all 2D or all 3D.

    Returns:
        the contacts as a tuple.

    Raises:
        ContactError: naming ``contacts`` or ``contacts[i].<field>``.
    """
    if isinstance(contacts, Contact):
        raise ContactError("expected a sequence of Contact, got a single Contact", field="contacts")
    contacts = tuple(contacts)
    if not contacts:
        raise ContactError("at least one contact is needed", field="contacts")
    for index, contact in enumerate(contacts):
        if not isinstance(contact, Contact):
            raise ContactError(f"expected a Contact, got {type(contact).__name__}", field=f"contacts[{index}]")
        if contact.dimension != contacts[0].dimension:
            raise ContactError(
                f"is {contact.dimension}D but contacts[0] is {contacts[0].dimension}D; "
                "all contacts must be planar or all spatial",
                field=f"contacts[{index}].position",
            )
    return contacts


def tangent_bases(normals: np.ndarray) -> np.ndarray:
    """Deterministic tangent directions for unit normals.

    In 2D the tangent is the normal turned by +90 degrees, ``t = (-n_y, n_x)``. In 3D, ``t1`` is the
    coordinate axis least aligned with the normal (lowest index on ties) projected onto the tangent
    plane and normalised, and ``t2 = n x t1``, so ``(n, t1, t2)`` is right-handed.

    Args:
        normals: unit normals, shape (k, 2) or (k, 3).

    Returns:
        shape (k, 1, 2) in 2D or (k, 2, 3) in 3D: ``[:, j]`` is tangent ``t_{j+1}`` of each normal.
    """
    normals = np.asarray(normals, dtype=np.float64)
    if normals.shape[1] == 2:
        return np.stack([-normals[:, 1], normals[:, 0]], axis=1)[:, None, :]
    axis = np.eye(3)[np.argmin(np.abs(normals), axis=1)]
    t1 = axis - np.sum(axis * normals, axis=1, keepdims=True) * normals
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross_rows(normals, t1)
    return np.stack([t1, t2], axis=1)
