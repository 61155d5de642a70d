"""Motion and grasp planning on OMPL: configuration space, RRTConnect, GraspRRT and the baseline."""

from graspplan.planning.ompl_setup import quiet_ompl

quiet_ompl("warn")
