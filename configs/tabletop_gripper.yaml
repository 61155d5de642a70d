# The mug among clutter, grasped with the Panda's parallel-jaw gripper.
extends: base.yaml
scene: tabletop_clutter
robot: panda_gripper
planner:
  preshape: open
