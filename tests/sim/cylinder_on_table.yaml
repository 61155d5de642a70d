# A 5 cm wide, 16 cm tall cylinder standing on a table in front of the Panda with the three-finger
# hand (table top at z = 0): the power grasp of tests/sim/test_fooling.py wraps it.
name: cylinder_on_table
robot: panda_barrett
target:
  name: cylinder
  primitive: {type: cylinder, radius: 0.025, height: 0.16}
  pose: {xyz: [0.7, 0.0, 0.08]}
  mass: 0.3
  friction: 0.8
  torsional_friction: 0.005
obstacles:
  - name: table
    primitive: {type: box, extents: [0.6, 0.8, 0.04]}
    pose: {xyz: [0.6, 0.0, -0.02]}
