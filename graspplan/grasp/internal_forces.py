"""Internal forces: contact forces that apply no net wrench, the null space of the grasp matrix.

Every solution of ``G f = w`` is ``f = G^+ w + (I - G^+ G) lambda`` for an arbitrary ``lambda``; the
second term ranges over ``null(G)``. Internal forces are what squeezing (holding) means.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspplan.grasp.grasp_matrix import numerical_rank


@dataclass(frozen=True, eq=False)
class InternalForces:
    """Null space of a grasp matrix in local contact coordinates.

    Attributes:
        basis: orthonormal basis of ``null(G)``, shape (m, k), one basis vector per column; in each
            column the first entry of at least half the largest magnitude is positive, so a
            one-dimensional basis is reproducible.
        pseudo_inverse: ``G^+``, shape (m, d).
    """

    basis: np.ndarray
    pseudo_inverse: np.ndarray

    @property
    def dimension(self) -> int:
        """``k = m - rank(G)``: how many independent ways the contacts can squeeze."""
        return int(self.basis.shape[1])

    def general_solution(self, wrench: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """``f = G^+ w + (I - G^+ G) lambda``: contact forces that apply ``wrench`` when it is reachable.

        Args:
            wrench: wrench the contacts should apply, shape (d,), scaled like ``G``.
            lam: arbitrary local force vector, shape (m,); only its null-space part matters.

        Returns:
            local contact forces, shape (m,).
        """
        # I - G^+ G is the orthogonal projector onto null(G) = basis basis^T
        return self.pseudo_inverse @ wrench + self.basis @ (self.basis.T @ lam)


def internal_forces(G: np.ndarray) -> InternalForces:
    """Orthonormal null-space basis and pseudo-inverse of the grasp matrix ``G`` (shape (d, m))."""
    u, s, vt = np.linalg.svd(G)
    rank = numerical_rank(s)
    basis = vt[rank:].T.copy()
    if basis.size:
        magnitude = np.abs(basis)
        leading = np.argmax(magnitude >= 0.5 * magnitude.max(axis=0), axis=0)
        basis *= np.sign(basis[leading, np.arange(basis.shape[1])])
    pinv = (vt[:rank].T / s[:rank]) @ u[:, :rank].T
    basis.setflags(write=False)
    pinv.setflags(write=False)
    return InternalForces(basis=basis, pseudo_inverse=pinv)
