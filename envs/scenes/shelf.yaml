# A duck inside the lower compartment of a shelf (boards at z = 0.2 and 0.44, 0.3 m deep).
name: shelf
robot: panda_barrett
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
target:
  name: duck
  mesh: {path: "pybullet_data:duck_vhacd.obj", scale: 0.045}    # 7.4 x 6.9 x 5.2 cm
  pose: {xyz: [0.64, 0.0, 0.1968], rpy: [1.5708, 0.0, 0.0]}
  mass: 0.1
  friction: 0.7
obstacles:
  - name: board_low
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.19]}
  - name: board_middle
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.45]}
  - name: board_top
    primitive: {type: box, extents: [0.3, 0.6, 0.02]}
    pose: {xyz: [0.7, 0.0, 0.75]}
  - name: wall_left
    primitive: {type: box, extents: [0.3, 0.02, 1.1]}
    pose: {xyz: [0.7, 0.31, 0.2]}
  - name: wall_right
    primitive: {type: box, extents: [0.3, 0.02, 1.1]}
    pose: {xyz: [0.7, -0.31, 0.2]}
  - name: wall_back
    primitive: {type: box, extents: [0.02, 0.64, 1.1]}
    pose: {xyz: [0.86, 0.0, 0.2]}
  - name: soccer_ball
    mesh: {path: "pybullet_data:soccerball.obj", scale: 0.06}
    pose: {xyz: [0.74, 0.17, 0.2312]}
  - name: blob_001
    mesh: {path: "pybullet_data:random_urdfs/001/001.obj", scale: 0.012}
    pose: {xyz: [0.72, -0.15, 0.2143]}
  - name: bunny
    mesh: {path: "pybullet_data:bunny.obj", scale: 0.04}
    pose: {xyz: [0.7, 0.05, 0.4994]}
