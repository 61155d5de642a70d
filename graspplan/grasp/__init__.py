"""Grasp analysis: contact models, grasp matrix, internal forces, closure, quality, grasp forces.

Start with :func:`analyze`; the building blocks below are what the planner calls in hot loops::

    from graspplan.grasp import Contact, analyze
    res = analyze([Contact(position=[0.05, 0, 0], normal=[-1, 0, 0], model="point_friction", friction=0.5),
                   Contact(position=[-0.05, 0, 0], normal=[1, 0, 0], model="point_friction", friction=0.5)])
"""

from graspplan.grasp.analysis import DEFAULT_METRICS, METRICS, GraspAnalysis, analyze
from graspplan.grasp.closure import is_force_closure, is_form_closure
from graspplan.grasp.contact import MODELS, Contact, check_contacts, tangent_bases
from graspplan.grasp.grasp_forces import GraspForces, grasp_forces
from graspplan.grasp.grasp_matrix import component_slices, grasp_matrix
from graspplan.grasp.internal_forces import InternalForces, internal_forces
from graspplan.grasp.linf_wrench_space import epsilon_linf
from graspplan.grasp.quality import epsilon_l1, singular_value_measures, volume_l1
from graspplan.grasp.wrench_frame import WrenchFrame
from graspplan.grasp.wrench_space import primitive_wrench_groups, primitive_wrenches

__all__ = [
    "DEFAULT_METRICS",
    "METRICS",
    "MODELS",
    "Contact",
    "GraspAnalysis",
    "GraspForces",
    "InternalForces",
    "WrenchFrame",
    "analyze",
    "check_contacts",
    "component_slices",
    "epsilon_l1",
    "epsilon_linf",
    "grasp_forces",
    "grasp_matrix",
    "internal_forces",
    "is_force_closure",
    "is_form_closure",
    "primitive_wrench_groups",
    "primitive_wrenches",
    "singular_value_measures",
    "tangent_bases",
    "volume_l1",
]
