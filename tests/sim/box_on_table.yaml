# A 5 x 5 x 12 cm box standing on a table in front of the Panda (table top at z = 0).
name: box_on_table
robot: panda_gripper
target:
  name: box
  primitive: {type: box, extents: [0.05, 0.05, 0.12]}
  pose: {xyz: [0.5, 0.0, 0.06]}
  mass: 0.2
  friction: 0.8
  torsional_friction: 0.002
obstacles:
  - name: table
    primitive: {type: box, extents: [0.6, 0.8, 0.04]}
    pose: {xyz: [0.55, 0.0, -0.02]}
