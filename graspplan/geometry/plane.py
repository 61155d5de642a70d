"""The support plane of a resting object: the table top, bin floor or shelf board under it.

An object resting on a support can only be grasped from the support's free side: no hand can
reach under a table. :class:`SupportPlane` holds that plane in one frame (usually the object's):
the points ``x`` with ``normal . x = offset``, the support filling the side ``normal . x < offset``
(the normal points away from the support, up for a table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from graspplan.errors import InputError
from graspplan.tolerances import TOL

# Digits a plane is rounded to in cache keys: 1e-9 m and 1e-9 in the normal, far below any
# geometric tolerance, so equal planes computed along different paths share a key.
_KEY_DIGITS = 9


@dataclass(frozen=True)
class SupportPlane:
    """A plane with a side that is solid: {x : normal . x = offset}, solid where normal . x < offset.

    Attributes:
        normal: (3,) unit normal, pointing away from the support (out of the solid side).
        offset: [m] the plane's signed distance from the frame's origin along ``normal``.
        side: (3,) a unit direction in the plane along the support's sides (a table's, bin floor's
            or board's edges: what stands on the support, its walls, is square with it), or None
            when the support has none.
    """

    normal: np.ndarray
    offset: float
    side: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not np.isfinite(self.offset):
            raise InputError(f"expected a finite (3,) normal and offset, got {n.tolist()}, {self.offset}",
                             field="support")
        norm = float(np.linalg.norm(n))
        if abs(norm - 1.0) > TOL.unit_normal:
            if norm < TOL.zero:
                raise InputError("the support plane's normal is zero", field="support")
            n = n / norm
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "offset", float(self.offset))
        if self.side is not None:
            d = np.asarray(self.side, dtype=float)
            d = d - (d @ n) * n if d.shape == (3,) else d
            if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < TOL.unit_normal:
                raise InputError(f"expected a finite (3,) direction not along the normal, got {np.asarray(self.side).tolist()}",
                                 field="support.side")
            object.__setattr__(self, "side", d / np.linalg.norm(d))

    @classmethod
    def from_point_and_normal(cls, point, normal) -> SupportPlane:
        """The plane through ``point`` (3,) [m] with ``normal`` (3,), pointing away from the support."""
        n = np.asarray(normal, dtype=float)
        n = n / max(float(np.linalg.norm(n)), TOL.zero)
        return cls(n, float(n @ np.asarray(point, dtype=float)))

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] of points (m, 3) above the plane (negative: inside the support), (m,)."""
        return np.asarray(points, dtype=float).reshape(-1, 3) @ self.normal - self.offset

    def transformed(self, T_b_a: np.ndarray) -> SupportPlane:
        """This plane (given in frame a) in frame b, for the rigid transform T_b_a (4, 4)."""
        T = np.asarray(T_b_a, dtype=float)
        n_b = T[:3, :3] @ self.normal
        side = None if self.side is None else T[:3, :3] @ self.side
        return SupportPlane(n_b, self.offset + float(n_b @ T[:3, 3]), side)

    def rotation(self) -> np.ndarray:
        """(3, 3) a rotation whose z axis is the normal and whose x axis is :attr:`side` (without
        one: the coordinate axis least aligned with the normal, made perpendicular): a frame
        standing on the plane, square with the support's sides."""
        z = self.normal
        if self.side is not None:
            x = self.side
        else:
            helper = np.eye(3)[int(np.argmin(np.abs(z)))]
            x = helper - (helper @ z) * z
            x /= np.linalg.norm(x)
        return np.column_stack([x, np.cross(z, x), z])

    def footprint_rotation(self, points: np.ndarray) -> np.ndarray:
        """(3, 3) a rotation whose z axis is the normal and whose x axis runs along the sides of the
        smallest-area rectangle, in the plane, around ``points`` (m, 3) projected onto it: the frame
        of an object's footprint on its support (a box standing on a face gets its own side
        directions, whatever its frame). The x axis is the rectangle's longer side's, its sign and
        the choice between equal sides fixed by :meth:`rotation`'s x axis (the nearer one)."""
        R = self.rotation()
        p = np.asarray(points, dtype=float).reshape(-1, 3) @ R[:, :2]  # in-plane coordinates
        if len(np.unique(p.round(12), axis=0)) < 3:
            return R
        T_2d, extents = trimesh.bounds.oriented_bounds_2D(p)
        axes = T_2d[:2, :2]  # rows: the rectangle's side directions in in-plane coordinates
        d = axes[int(np.argmax(extents))] if abs(extents[0] - extents[1]) > TOL.surface_m else \
            axes[int(np.argmax(np.abs(axes[:, 0])))]
        d = d if d[0] >= 0 else -d
        x = R[:, :2] @ d
        x /= np.linalg.norm(x)
        return np.column_stack([x, np.cross(self.normal, x), self.normal])

    @property
    def point(self) -> np.ndarray:
        """(3,) the point of the plane nearest the frame's origin [m]."""
        return self.offset * self.normal

    def key(self) -> list[float]:
        """[n_x, n_y, n_z, offset] and, with a side, [s_x, s_y, s_z] after them, rounded: the plane as
        cache keys hold it."""
        values = (*self.normal, self.offset) + (() if self.side is None else tuple(self.side))
        return [round(float(v), _KEY_DIGITS) + 0.0 for v in values]
