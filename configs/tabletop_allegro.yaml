# The mug among clutter on the table, grasped with the Allegro hand (power pre-shape).
extends: base.yaml
scene: tabletop_clutter
robot: panda_allegro
planner:
  preshape: power
