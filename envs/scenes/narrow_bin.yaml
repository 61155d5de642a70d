# A cylinder standing in a narrow bin (14 x 14 cm inside, 12 cm walls) on a table, a lego brick
# in a corner. The cylinder stands 4 cm above the walls: the Panda hand (20 cm long) cannot enter
# the bin, its jaws (2 cm from the walls) reach 3 cm down the cylinder; the three-finger hand's
# fingers reach into the bin. With 15 cm walls over a 12 cm cylinder the Panda hand sat on the
# walls before its jaws got past the cylinder's top, and every three-finger grasp of the grasp
# set had its fingertips in the floor.
name: narrow_bin
robot: panda_gripper
base: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
target:
  name: cylinder
  primitive: {type: cylinder, radius: 0.028, height: 0.16}      # 5.6 cm across
  pose: {xyz: [0.55, 0.0, 0.091]}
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
    primitive: {type: box, extents: [0.01, 0.16, 0.12]}
    pose: {xyz: [0.475, 0.0, 0.07]}
  - name: bin_wall_back
    primitive: {type: box, extents: [0.01, 0.16, 0.12]}
    pose: {xyz: [0.625, 0.0, 0.07]}
  - name: bin_wall_left
    primitive: {type: box, extents: [0.14, 0.01, 0.12]}
    pose: {xyz: [0.55, 0.075, 0.07]}
  - name: bin_wall_right
    primitive: {type: box, extents: [0.14, 0.01, 0.12]}
    pose: {xyz: [0.55, -0.075, 0.07]}
  - name: lego
    mesh: {path: "pybullet_data:lego/lego.obj", scale: 0.1, convex_hull: true}  # not watertight
    pose: {xyz: [0.485, -0.068, 0.0428]}
