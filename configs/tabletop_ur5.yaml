# The mug among clutter on the table, grasped by the UR5 with the three-finger hand
# (envs/robots/ur5_barrett.yaml, made with graspplan robot setup), from the Panda's base pose.
extends: base.yaml
scene: tabletop_clutter
robot: ur5_barrett
planner:
  preshape: spherical
