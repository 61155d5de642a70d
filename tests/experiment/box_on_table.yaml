# A 5 x 5 x 10 cm box on a table in front of the Panda with the three-finger hand (table top z = 0).
# Primitives only, so it loads fast.
name: box_on_table
robot: panda_barrett
target:
  name: box
  primitive: {type: box, extents: [0.05, 0.05, 0.10]}
  pose: {xyz: [0.5, 0.0, 0.05]}
  mass: 0.2
  friction: 0.8
  torsional_friction: 0.002
obstacles:
  - name: table
    primitive: {type: box, extents: [0.6, 0.8, 0.04]}
    pose: {xyz: [0.55, 0.0, -0.02]}
