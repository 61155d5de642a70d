"""Ferrari-Canny epsilon over the L-infinity grasp wrench space, from candidate facet normals.

The L-infinity wrench space (every normal force at most 1) is the Minkowski sum
``P = P_1 + ... + P_n`` of the per-contact polytopes ``P_i = conv({0} U primitives_i)``. Its
hull in 6D has tens of thousands of facets already for three fingers, so it is not built. Instead:

* ``epsilon = max(0, min over unit u of h(u))`` with the support function
  ``h(u) = sum_i max(0, max_k u . w_ik)``; any unit ``u`` gives an upper bound, and the minimum is
  attained at a facet normal of ``P``.
* A facet of ``P`` is a sum of faces ``F_i`` of the ``P_i`` whose directions span a hyperplane;
  taking sub-faces, one can always pick faces with dimensions summing to exactly ``d - 1``. So
  the normals of all such face choices (a few thousand to a few hundred thousand) contain every
  facet normal, and the smallest ``h`` over them is epsilon, exactly.

Each ``P_i`` has at most a few dozen faces (a pyramid over the cone-edge polygon), found with qhull
in the span of ``P_i`` and closing the facets' vertex sets under intersection.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from graspplan.grasp.grasp_matrix import numerical_rank
from graspplan.grasp.quality import wrench_hull
from graspplan.tolerances import TOL

_CHUNK = 20000  # candidate normals evaluated per batch (bounds memory)


def _span(points: np.ndarray) -> np.ndarray:
    """Orthonormal rows spanning the directions of ``points - points[0]``, shape (rank, d)."""
    _, s, vt = np.linalg.svd(points - points[0], full_matrices=False)
    rank = numerical_rank(s) if s.size and s[0] > TOL.zero else 0
    return vt[:rank]


def face_directions(points: np.ndarray) -> list[np.ndarray]:
    """Direction spaces of every face of ``conv(points)`` of dimension >= 1, the polytope included.

    Args:
        points: shape (k, d).

    Returns:
        one array of orthonormal rows per face, shape (face dimension, d).
    """
    whole = _span(points)
    rank = whole.shape[0]
    if rank <= 1:
        return [whole] if rank else []
    hull = wrench_hull((points - points[0]) @ whole.T)  # full-dimensional in its own span
    # group simplices by their hyperplane: coplanar simplices make one facet
    planes: dict[tuple, set[int]] = {}
    for simplex, equation in zip(hull.simplices, np.round(hull.equations, 9)):
        planes.setdefault(tuple(equation), set()).update(simplex.tolist())
    faces = {frozenset(vertices) for vertices in planes.values()}
    frontier = set(faces)
    while frontier:  # every proper face is an intersection of facets
        found = {a & b for a in frontier for b in faces if len(a & b) >= 2} - faces
        faces |= found
        frontier = found
    return [whole] + [_span(points[sorted(face)]) for face in faces]


def _compositions(total: int, limits: Sequence[int]) -> list[tuple[int, ...]]:
    """All tuples ``k`` with ``0 <= k_i <= limits[i]`` summing to ``total``."""
    if not limits:
        return [()] if total == 0 else []
    return [
        (first, *rest)
        for first in range(min(limits[0], total) + 1)
        for rest in _compositions(total - first, limits[1:])
    ]


def _hyperplane_normals(directions: np.ndarray) -> np.ndarray:
    """Generalised cross products: for each (d - 1, d) matrix, the vector of signed maximal minors.

    It is orthogonal to every row and zero exactly when the rows do not span a hyperplane
    (five times faster than an SVD per matrix).
    """
    dim = directions.shape[2]
    normals = np.empty((directions.shape[0], dim))
    for column in range(dim):
        minors = np.delete(directions, column, axis=2)
        normals[:, column] = (-1) ** column * np.linalg.det(minors)
    return normals


def _support(normals: np.ndarray, wrenches: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """``min(h(u), h(-u))`` for each row ``u`` of ``normals``, shape (K,)."""
    products = normals @ wrenches.T
    up = np.clip(np.maximum.reduceat(products, starts, axis=1), 0.0, None).sum(axis=1)
    down = np.clip(-np.minimum.reduceat(products, starts, axis=1), 0.0, None).sum(axis=1)
    return np.minimum(up, down)


def epsilon_linf(groups: Sequence[np.ndarray]) -> float:
    """Ferrari-Canny epsilon over the L-infinity grasp wrench space (each normal force at most 1).

    Exact (see the module docstring). The cost grows with the number of face choices; with 8 cone
    edges in 3D, measured on the 2-core development machine under load: about 0.02 s for 3 hard
    fingers, 1 s for 4, 10 s for 5 and 80 s for 6 (milliseconds in 2D). For scoring in a loop use
    :func:`~graspplan.grasp.quality.epsilon_l1`.

    Args:
        groups: primitive wrenches per contact, each shape (k_i, d).

    Returns:
        radius of the largest origin-centred ball inside the L-infinity wrench space; 0 when the
        origin is not strictly inside or the space is flat.
    """
    dim = groups[0].shape[1]
    wrenches = np.vstack(groups)
    starts = np.cumsum([0] + [len(g) for g in groups[:-1]])
    # per contact: face direction bases grouped by face dimension
    by_dimension = []
    for group in groups:
        faces: dict[int, list[np.ndarray]] = {}
        for basis in face_directions(np.vstack([np.zeros((1, dim)), group])):
            faces.setdefault(basis.shape[0], []).append(basis)
        by_dimension.append({k: np.array(v) for k, v in faces.items()})
    limits = [max(faces, default=0) for faces in by_dimension]
    nearest = np.inf
    for composition in _compositions(dim - 1, limits):
        # an r-dimensional polytope has faces of every dimension 1..r, so faces[k] exists
        chosen = [faces[k] for faces, k in zip(by_dimension, composition) if k > 0]
        counts = [len(bases) for bases in chosen]
        for flat in _index_chunks(counts):
            directions = np.concatenate([bases[index] for bases, index in zip(chosen, flat)], axis=1)
            normals = _hyperplane_normals(directions)
            length = np.linalg.norm(normals, axis=1)
            spanning = length > TOL.rank  # rows are unit within each face, so this is a relative test
            if np.any(spanning):
                unit = normals[spanning] / length[spanning, None]
                nearest = min(nearest, float(np.min(_support(unit, wrenches, starts))))
    return nearest if np.isfinite(nearest) and nearest > TOL.closure else 0.0


def _index_chunks(counts: Sequence[int]):
    """Yield index arrays (one per factor) covering the Cartesian product of ``range(c)``, in chunks."""
    total = int(np.prod(counts))
    for begin in range(0, total, _CHUNK):
        flat = np.arange(begin, min(begin + _CHUNK, total))
        yield np.unravel_index(flat, counts)
