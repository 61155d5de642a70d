# A cylinder standing in a narrow bin (14 x 14 cm inside, 10 cm walls) on a table, a lego brick
# in a corner. The walls leave the gripper's jaws 2 cm on either side; with 15 cm walls the
# Panda hand (20 cm long) sat on the walls before its jaws got past the cylinder's top.
name: narrow_bin
robot: panda_gripper
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
target:
  name: cylinder
  primitive: {type: cylinder, radius: 0.028, height: 0.12}      # 5.6 cm across
  pose: {xyz: [0.55, 0.0, 0.071]}
  mass: 0.2
  friction: 0.6
  torsional_friction: 0.005    # soft jaw pads (as on the tabletop): a two-jaw pinch resists twist
obstacles:
  - name: table
    primitive: {type: box, extents: [0.8, 1.2, 0.04]}
    pose: {xyz: [0.65, 0.0, -0.02]}
  - name: bin_floor
    primitive: {type: box, extents: [0.16, 0.16, 0.01]}
    pose: {xyz: [0.55, 0.0, 0.005]}
  - name: bin_wall_front
    primitive: {type: box, extents: [0.01, 0.16, 0.10]}
    pose: {xyz: [0.475, 0.0, 0.06]}
  - name: bin_wall_back
    primitive: {type: box, extents: [0.01, 0.16, 0.10]}
    pose: {xyz: [0.625, 0.0, 0.06]}
  - name: bin_wall_left
    primitive: {type: box, extents: [0.14, 0.01, 0.10]}
    pose: {xyz: [0.55, 0.075, 0.06]}
  - name: bin_wall_right
    primitive: {type: box, extents: [0.14, 0.01, 0.10]}
    pose: {xyz: [0.55, -0.075, 0.06]}
  - name: lego
    mesh: {path: "pybullet_data:lego/lego.obj", scale: 0.1}
    pose: {xyz: [0.485, -0.068, 0.0428]}
