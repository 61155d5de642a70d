"""The grasp database across objects: grasp sets of many objects in one SQLite file, queried by shape.

>>> from graspplan.db import GraspDatabase, build_database, folder_sources
>>> build_database("grasps.db", folder_sources("meshes/"), ["panda_barrett"])   # tasks on Ray
>>> result = GraspDatabase("grasps.db").query(mesh, "panda_barrett", k=5)
>>> result.grasp_set                  # grasps for ``mesh``, transferred and re-checked, best first

Modules: :mod:`~graspplan.db.store` (schema, the one writer, reads), :mod:`~graspplan.db.descriptor`
(the shape descriptor and principal frame), :mod:`~graspplan.db.sources` (pools and folders of
meshes), :mod:`~graspplan.db.build` (jobs, tasks, resuming), :mod:`~graspplan.db.transfer`
(alignment and refinement) and :mod:`~graspplan.db.query` (k nearest objects, transferred grasps).
"""

from graspplan.db.build import DATABASE_SYNTHESIS, BuildSummary, build_database
from graspplan.db.descriptor import ShapeDescriptor, descriptor_distance, shape_descriptor
from graspplan.db.query import GraspDatabase, Neighbour, QueryResult
from graspplan.db.sources import ObjectSource, folder_sources
from graspplan.db.store import GraspStore

__all__ = [
    "DATABASE_SYNTHESIS",
    "BuildSummary",
    "GraspDatabase",
    "GraspStore",
    "Neighbour",
    "ObjectSource",
    "QueryResult",
    "ShapeDescriptor",
    "build_database",
    "descriptor_distance",
    "folder_sources",
    "shape_descriptor",
]
