# The mug among clutter, grasped with the Panda's parallel-jaw gripper. The ranked-grasp baseline
# (grasp set + IK + RRTConnect) is the default here: Grasp-RRT's approach does not yet find
# two-jaw grasps of the mug (try --planner grasp_rrt).
extends: base.yaml
scene: tabletop_clutter
robot: panda_gripper
planner:
  name: ranked_rrtconnect
  preshape: open
