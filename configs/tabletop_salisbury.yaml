# The mug among clutter on the table, grasped with the Salisbury-style hand (wide pre-shape).
extends: base.yaml
scene: tabletop_clutter
robot: panda_salisbury
planner:
  preshape: wide
