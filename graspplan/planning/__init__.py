"""Motion and grasp planning on OMPL: configuration space, RRTConnect, GraspRRT and the baseline.

OMPL writes its log to stderr itself (its Python bindings cannot route it to ``logging``); importing
this package lowers it to errors only, as its warnings ("skipping invalid goal state") are routine
for a lazily sampled goal region. Call :func:`quiet_ompl` to change it.
"""

from graspplan.planning.ompl_setup import quiet_ompl

quiet_ompl("error")
