# A mug among six other objects on a table in front of the Panda. Table top at z = 0.
name: tabletop_clutter
robot: panda_gripper
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
target:
  name: mug
  mesh: {path: "pybullet_data:objects/mug_col.obj", scale: 0.75}   # body 6.2 cm across
  pose: {xyz: [0.5, 0.0, 0.001], rpy: [0.0, 0.0, 0.0]}
  mass: 0.25
  friction: 0.8
  torsional_friction: 0.005
obstacles:
  - name: table
    primitive: {type: box, extents: [0.8, 1.2, 0.04]}
    pose: {xyz: [0.65, 0.0, -0.02]}
  - name: duck
    mesh: {path: "pybullet_data:duck_vhacd.obj", scale: 0.045}
    pose: {xyz: [0.5, -0.15, -0.0032], rpy: [1.5708, 0.0, 0.0]}
  - name: soccer_ball
    mesh: {path: "pybullet_data:soccerball.obj", scale: 0.06}
    pose: {xyz: [0.62, 0.08, 0.0312]}
  - name: teddy
    mesh: {path: "pybullet_data:teddy2_VHACD_CHs.obj", scale: 0.08}
    pose: {xyz: [0.33, 0.10, 0.0003]}
  - name: lego
    mesh: {path: "pybullet_data:lego/lego.obj", scale: 0.1, convex_hull: true}  # not watertight
    pose: {xyz: [0.62, -0.10, 0.0328]}
  - name: blob_000
    mesh: {path: "pybullet_data:random_urdfs/000/000.obj", scale: 0.015}
    pose: {xyz: [0.38, -0.12, 0.0167]}
  - name: jenga_block
    primitive: {type: box, extents: [0.15, 0.05, 0.03]}
    pose: {xyz: [0.7, 0.0, 0.016]}
