"""``graspplan analyze FILE.yaml``: analyse the grasp in a contacts file and report it."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from graspplan.grasp.analysis import GraspAnalysis
    from graspplan.grasp.contacts_file import GraspProblem

_MEASURES = (
    ("epsilon_l1", "epsilon (L1)"),
    ("epsilon_linf", "epsilon (L-inf)"),
    ("volume", "wrench-space volume"),
    ("min_singular_value", "smallest singular value"),
    ("isotropy", "isotropy"),
)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="analyse a grasp given as a contacts file",
        description="Grasp matrix, internal forces, force/form closure, quality and grasp forces of the "
        "contacts in FILE (see configs/contacts/ for examples).",
    )
    parser.add_argument("file", metavar="FILE.yaml", help="contacts file")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    parser.add_argument(
        "--metrics",
        metavar="NAMES",
        help="comma-separated quality measures to compute, or 'all' (default: all but epsilon_linf; "
        "choices: epsilon_l1, epsilon_linf, volume, min_singular_value, isotropy)",
    )
    parser.set_defaults(func=run)


def _vector(values) -> str:
    return "[" + ", ".join(f"{v:+.4g}" for v in values) + "]"


def _yes_no(flag: bool) -> str:
    return "yes" if flag else "no"


def _component_names(dimension: int, count: int) -> tuple[str, ...]:
    """Names of a contact's local force components, in order."""
    names = ("f_n", "f_t") if dimension == 2 else ("f_n", "f_t1", "f_t2", "m_n")
    return names[:count]


def format_report(problem: GraspProblem, result: GraspAnalysis) -> str:
    """Human-readable report of an analysis."""
    dim = problem.contacts[0].dimension
    lines = [
        f"Grasp analysis of {problem.source}",
        f"  {len(problem.contacts)} contacts, {'planar' if dim == 2 else 'spatial'} "
        f"(wrench dimension {result.dimension}), torque scale {result.torque_scale:.4g} m, "
        + ("exact 2D friction cones" if dim == 2 else f"{problem.cone_edges} cone edges"),
        "",
        "  #  model           position (m)                  normal                        mu     gamma (m)",
    ]
    for index, contact in enumerate(problem.contacts):
        lines.append(
            f"  {index:<2} {contact.model:<15} {_vector(contact.position):<29} {_vector(contact.normal):<29} "
            f"{contact.friction:<6.3g} {contact.torsional_friction:.3g}"
        )
    full = "full" if result.rank == result.dimension else "deficient"
    lines += [
        "",
        f"  grasp matrix        {result.grasp_matrix.shape[0]} x {result.grasp_matrix.shape[1]}, "
        f"rank {result.rank} ({full})",
        f"  internal forces     {result.internal_forces.dimension}-dimensional",
        f"  force closure       {_yes_no(result.force_closure)}",
        f"  form closure        {_yes_no(result.form_closure)}",
        "",
        "  quality (unit-free, 0 when not in force closure)",
    ]
    for name, label in _MEASURES:
        value = getattr(result, name)
        shown = "not computed (--metrics " + name + ")" if value is None else f"{value:.6g}"
        lines.append(f"    {label:<25} {shown}")
    if result.grasp_forces is not None:
        forces = result.grasp_forces
        lines += ["", f"  grasp forces against external wrench {_vector(problem.external_wrench)}"]
        if not forces.feasible:
            lines.append("    infeasible: no forces inside the friction cones balance it")
        else:
            lines.append(f"    largest normal force {forces.max_normal_force:.6g} N")
            for index, (contact, force) in enumerate(zip(problem.contacts, forces.forces)):
                names = _component_names(contact.dimension, len(force))
                shown = "  ".join(f"{name} {value:+.4g}" for name, value in zip(names, force))
                lines.append(f"    contact {index}: {shown}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from graspplan.errors import InputError
    from graspplan.grasp.analysis import METRICS
    from graspplan.grasp.contacts_file import load_contacts_file

    metrics = None
    if args.metrics is not None:
        names = [name.strip() for name in args.metrics.split(",") if name.strip()]
        metrics = METRICS if names == ["all"] else names
        unknown = [name for name in metrics if name not in METRICS]
        if unknown or not metrics:
            raise InputError(f"unknown metric {unknown[0]!r}; expected 'all' or some of {', '.join(METRICS)}"
                             if unknown else f"expected 'all' or some of {', '.join(METRICS)}", field="--metrics")
    problem = load_contacts_file(args.file)
    result = problem.analyze(metrics=metrics)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(format_report(problem, result))
    return 0
