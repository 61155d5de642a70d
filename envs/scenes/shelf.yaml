# A duck inside the lower compartment of a shelf (boards at z = 0.2 and 0.59, 0.3 m deep, 0.6 m
# wide). The compartment is tall enough for a hand to reach in over the duck and lift it; with the
# middle board at 0.44 neither hand fitted: the fingers hit the lower board from the front, and the
# wrist hit the middle board from above.
name: shelf
robot: panda_barrett
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
target:
  name: duck
  mesh: {path: "pybullet_data:duck_vhacd.obj", scale: 0.045}    # 7.4 x 6.9 x 5.2 cm
  pose: {xyz: [0.64, 0.0, 0.1968], rpy: [1.5708, 0.0, 0.0]}
  mass: 0.1
  friction: 0.7
  torsional_friction: 0.005    # soft jaw pads (as on the tabletop): a two-jaw pinch resists twist
obstacles:
  - name: board_low
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.19]}
  - name: board_middle
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.60]}
  - name: board_top
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.90]}
  - name: wall_left
    primitive: {type: box, extents: [0.3, 0.02, 1.3]}
    pose: {xyz: [0.7, 0.31, 0.3]}
  - name: wall_right
    primitive: {type: box, extents: [0.3, 0.02, 1.3]}
    pose: {xyz: [0.7, -0.31, 0.3]}
  - name: wall_back
    primitive: {type: box, extents: [0.02, 0.64, 1.3]}
    pose: {xyz: [0.86, 0.0, 0.3]}
  - name: soccer_ball
    mesh: {path: "pybullet_data:soccerball.obj", scale: 0.06}
    pose: {xyz: [0.74, 0.17, 0.2312]}
  - name: blob_001
    mesh: {path: "pybullet_data:random_urdfs/001/001.obj", scale: 0.012}
    pose: {xyz: [0.72, -0.15, 0.2143]}
  - name: bunny
    mesh: {path: "pybullet_data:bunny.obj", scale: 0.04}
    pose: {xyz: [0.7, 0.05, 0.6494]}
