# The duck in the lower compartment of a shelf, grasped with the three-finger hand.
extends: base.yaml
scene: shelf
robot: panda_barrett
planner:
  preshape: spherical
