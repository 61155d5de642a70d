# The mug among clutter on the table, grasped with the three-finger (Barrett-style) hand.
extends: base.yaml
scene: tabletop_clutter
robot: panda_barrett
planner:
  preshape: spherical
