# The cylinder standing in a narrow bin, grasped with the parallel-jaw gripper.
extends: base.yaml
scene: narrow_bin
robot: panda_gripper
planner:
  preshape: open
