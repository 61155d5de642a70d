"""Where torques are taken and how they are made unit-free.

Every wrench in graspplan.grasp is ``(f, m / L)``: the force (newtons) and the moment about the
object's centre of mass divided by ``L = torque_scale`` (metres), so both parts are in newtons and
wrench-space measures do not depend on the length unit. In 2D a wrench is ``(f_x, f_y, m_z / L)``
(dimension 3), in 3D ``(f_x, f_y, f_z, m_x / L, m_y / L, m_z / L)`` (dimension 6).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from graspplan.errors import InputError
from graspplan.grasp.contact import Contact
from graspplan.grasp.vectors import cross_rows
from graspplan.tolerances import TOL


def wrench_dimension(dimension: int) -> int:
    """Wrench dimension for a planar (2) or spatial (3) grasp: 3 or 6."""
    return 3 if dimension == 2 else 6


def _cross(arms: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """Moments ``arm x force``, shape (k,) in 2D, (k, 3) in 3D."""
    if arms.shape[1] == 2:
        return arms[:, 0] * forces[:, 1] - arms[:, 1] * forces[:, 0]
    return cross_rows(arms, forces)


@dataclass(frozen=True, eq=False)
class WrenchFrame:
    """Reference point and torque scale of a grasp.

    Attributes:
        center_of_mass: point torques are taken about, shape (2,) or (3,), metres.
        torque_scale: length ``L`` > 0 the moments are divided by, metres.
    """

    center_of_mass: np.ndarray
    torque_scale: float

    @classmethod
    def for_contacts(
        cls, contacts: Sequence[Contact], center_of_mass: Any = None, torque_scale: Any = None
    ) -> WrenchFrame:
        """Validate ``center_of_mass`` and ``torque_scale`` for (already checked) ``contacts``.

        Args:
            contacts: a non-empty sequence of contacts of one dimension (see ``check_contacts``).
            center_of_mass: shape (dim,), metres; default the origin.
            torque_scale: metres, > 0; default the largest distance of a contact from the centre
                of mass.

        Raises:
            InputError: field ``center_of_mass`` or ``torque_scale``.
        """
        dim = contacts[0].dimension
        if center_of_mass is None:
            com = np.zeros(dim)
        else:
            try:
                com = np.array(center_of_mass, dtype=np.float64)
            except (TypeError, ValueError):
                com = np.full(0, np.nan)
            if com.shape != (dim,) or not np.all(np.isfinite(com)):
                raise InputError(
                    f"must be a finite {dim}-vector like the contact positions (got {center_of_mass!r})",
                    field="center_of_mass",
                )
        if torque_scale is None:
            radius = float(np.max(np.linalg.norm(np.array([c.position for c in contacts]) - com, axis=1)))
            if radius <= TOL.zero:
                raise InputError(
                    "cannot default: every contact lies at the centre of mass; give a torque_scale > 0",
                    field="torque_scale",
                )
            scale = radius
        else:
            if isinstance(torque_scale, bool) or not isinstance(torque_scale, (int, float, np.floating, np.integer)):
                raise InputError(f"must be a number > 0 in metres (got {torque_scale!r})", field="torque_scale")
            scale = float(torque_scale)
            if not np.isfinite(scale) or scale <= 0.0:
                raise InputError(f"must be a finite number > 0 in metres (got {scale!r})", field="torque_scale")
        com.setflags(write=False)
        return cls(center_of_mass=com, torque_scale=scale)

    @property
    def dimension(self) -> int:
        """Wrench dimension: 3 (planar) or 6 (spatial)."""
        return wrench_dimension(self.center_of_mass.shape[0])

    def force_wrenches(self, points: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Scaled wrenches of forces applied at points.

        Args:
            points: application points, shape (k, dim), metres.
            forces: forces, shape (k, dim), newtons.

        Returns:
            shape (k, wrench dimension): ``(f, (p - c) x f / L)`` per row.
        """
        moments = _cross(points - self.center_of_mass, forces) / self.torque_scale
        return np.column_stack([forces, moments])

    def moment_wrenches(self, axes: np.ndarray, moments: np.ndarray) -> np.ndarray:
        """Scaled wrenches of pure moments (3D only: torsion about a contact normal).

        Args:
            axes: unit moment axes, shape (k, 3).
            moments: moment magnitudes, shape (k,), newton-metres.

        Returns:
            shape (k, 6): ``(0, m axis / L)`` per row.
        """
        return np.column_stack([np.zeros_like(axes), axes * (moments / self.torque_scale)[:, None]])

    def scale_wrench(self, wrench: Any, field: str = "external_wrench") -> np.ndarray:
        """Turn a physical wrench ``(f [N], m [N m])`` into the scaled one ``(f, m / L)``.

        Raises:
            InputError: ``field`` is not a finite vector of the wrench dimension.
        """
        try:
            vector = np.array(wrench, dtype=np.float64)
        except (TypeError, ValueError):
            vector = np.full(0, np.nan)
        dim = self.dimension
        if vector.shape != (dim,) or not np.all(np.isfinite(vector)):
            planar = "a planar grasp" if dim == 3 else "a spatial grasp"
            raise InputError(
                f"must be {dim} finite numbers for {planar}, forces then moments (got {wrench!r})", field=field
            )
        force_dim = 2 if dim == 3 else 3
        vector[force_dim:] /= self.torque_scale
        return vector
