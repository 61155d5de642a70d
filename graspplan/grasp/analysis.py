"""One call that analyses a grasp: grasp matrix, internal forces, closure, quality, grasp forces."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from graspplan.errors import InputError
from graspplan.grasp.closure import frictionless_wrenches, is_force_closure
from graspplan.grasp.contact import Contact, check_contacts
from graspplan.grasp.grasp_forces import GraspForces, check_min_normal_force, grasp_forces_in_frame
from graspplan.grasp.grasp_matrix import grasp_matrix_in_frame, numerical_rank
from graspplan.grasp.internal_forces import InternalForces, internal_forces
from graspplan.grasp.linf_wrench_space import epsilon_linf
from graspplan.grasp.quality import epsilon_of_hull, singular_value_measures, wrench_hull
from graspplan.grasp.wrench_frame import WrenchFrame
from graspplan.grasp.wrench_space import check_cone_edges, primitive_wrench_groups_in_frame

METRICS = ("epsilon_l1", "epsilon_linf", "volume", "min_singular_value", "isotropy")
"""Quality measures :func:`analyze` can compute."""

DEFAULT_METRICS = ("epsilon_l1", "volume", "min_singular_value", "isotropy")
"""What ``metrics=None`` computes: everything but ``epsilon_linf``, which takes seconds for 5 or more fingers."""


def check_metrics(metrics: Iterable[str] | None) -> frozenset[str]:
    """Return the requested metric names (None: :data:`DEFAULT_METRICS`), or raise InputError."""
    if metrics is None:
        return frozenset(DEFAULT_METRICS)
    if isinstance(metrics, str):
        metrics = [metrics]
    chosen = frozenset(metrics)
    unknown = sorted(chosen - set(METRICS))
    if unknown:
        raise InputError(f"unknown metric {unknown[0]!r}; expected some of {', '.join(METRICS)}", field="metrics")
    return chosen


@dataclass(frozen=True, eq=False)
class GraspAnalysis:
    """Everything :func:`analyze` found out about a grasp.

    Wrench-space quantities are unit-free (moments divided by ``torque_scale``). A quality measure
    is None when it was not requested and 0 when the grasp is not in force closure.

    Attributes:
        dimension: wrench dimension, 3 (planar) or 6 (spatial).
        rank: numerical rank of the grasp matrix.
        grasp_matrix: ``G``, shape (dimension, total local components).
        internal_forces: null space of ``G`` (basis shape (components, k)).
        force_closure: whether the contacts resist every external wrench.
        form_closure: whether they would even without friction.
        epsilon_l1, epsilon_linf: Ferrari-Canny epsilon over the L1 / L-infinity wrench space.
        volume: volume of the L1 grasp wrench space.
        min_singular_value, isotropy: smallest singular value of ``G`` and smallest / largest.
        grasp_forces: forces balancing the external wrench, None when none was given.
        torque_scale: length the moments were divided by, metres.
    """

    dimension: int
    rank: int
    grasp_matrix: np.ndarray
    internal_forces: InternalForces
    force_closure: bool
    form_closure: bool
    epsilon_l1: float | None
    epsilon_linf: float | None
    volume: float | None
    min_singular_value: float | None
    isotropy: float | None
    grasp_forces: GraspForces | None
    torque_scale: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the keys of ``graspplan analyze --json``.

        ``grasp_matrix`` is a list of rows; ``internal_forces.basis`` a list of basis vectors;
        ``grasp_forces`` is present only when an external wrench was given.
        """
        out: dict[str, Any] = {
            "dimension": self.dimension,
            "rank": self.rank,
            "grasp_matrix": (self.grasp_matrix + 0.0).tolist(),  # + 0.0 turns -0.0 into 0.0
            "internal_forces": {
                "dimension": self.internal_forces.dimension,
                "basis": (self.internal_forces.basis.T + 0.0).tolist(),
            },
            "force_closure": self.force_closure,
            "form_closure": self.form_closure,
            "epsilon_l1": self.epsilon_l1,
            "epsilon_linf": self.epsilon_linf,
            "volume": self.volume,
            "min_singular_value": self.min_singular_value,
            "isotropy": self.isotropy,
        }
        if self.grasp_forces is not None:
            out["grasp_forces"] = self.grasp_forces.to_dict()
        return out


def analyze(
    contacts: Sequence[Contact],
    center_of_mass: Any = None,
    torque_scale: Any = None,
    cone_edges: int = 8,
    external_wrench: Any = None,
    min_normal_force: Any = 0.0,
    metrics: Iterable[str] | None = None,
) -> GraspAnalysis:
    """Analyse a grasp.

    Args:
        contacts: the grasp's contacts, all 2D or all 3D, in one frame.
        center_of_mass: point moments are taken about, metres; default the origin.
        torque_scale: metres the moments are divided by; default the largest contact distance
            from the centre of mass.
        cone_edges: edges per 3D friction cone (>= 3); 2D cones are exact.
        external_wrench: wrench acting on the object from outside, ``(f [N], m [N m])``, length 3 or
            6; when given, the grasp forces balancing it are computed.
        min_normal_force: lower bound on each normal force for the grasp forces, newtons.
        metrics: names from :data:`METRICS` to compute; None means :data:`DEFAULT_METRICS`.

    Returns:
        a frozen :class:`GraspAnalysis`.

    Raises:
        ContactError, InputError: naming the bad field, e.g. ``contacts[2].position``.
    """
    contacts = check_contacts(contacts)
    frame = WrenchFrame.for_contacts(contacts, center_of_mass, torque_scale)
    cone_edges = check_cone_edges(cone_edges)
    wanted = check_metrics(metrics)
    min_normal_force = check_min_normal_force(min_normal_force)
    scaled_wrench = None if external_wrench is None else frame.scale_wrench(external_wrench)

    G = grasp_matrix_in_frame(contacts, frame)
    G.setflags(write=False)
    groups = primitive_wrench_groups_in_frame(contacts, frame, cone_edges)
    force_closure = is_force_closure(np.vstack(groups))
    measures: dict[str, float | None] = dict.fromkeys(METRICS)
    for name in wanted:
        measures[name] = 0.0
    if force_closure:
        if wanted & {"epsilon_l1", "volume"}:
            hull = wrench_hull(np.vstack(groups))
            if "epsilon_l1" in wanted:
                measures["epsilon_l1"] = epsilon_of_hull(hull)
            if "volume" in wanted and hull is not None:
                measures["volume"] = float(hull.volume)
        if "epsilon_linf" in wanted:
            measures["epsilon_linf"] = epsilon_linf(groups)
        if wanted & {"min_singular_value", "isotropy"}:
            smallest, isotropy = singular_value_measures(G)
            if "min_singular_value" in wanted:
                measures["min_singular_value"] = smallest
            if "isotropy" in wanted:
                measures["isotropy"] = isotropy
    forces = None
    if scaled_wrench is not None:
        forces = grasp_forces_in_frame(contacts, frame, scaled_wrench, min_normal_force, cone_edges)
    return GraspAnalysis(
        dimension=frame.dimension,
        rank=numerical_rank(np.linalg.svd(G, compute_uv=False)),
        grasp_matrix=G,
        internal_forces=internal_forces(G),
        force_closure=force_closure,
        form_closure=is_force_closure(frictionless_wrenches(contacts, frame)),
        epsilon_l1=measures["epsilon_l1"],
        epsilon_linf=measures["epsilon_linf"],
        volume=measures["volume"],
        min_singular_value=measures["min_singular_value"],
        isotropy=measures["isotropy"],
        grasp_forces=forces,
        torque_scale=frame.torque_scale,
    )
