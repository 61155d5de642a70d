# Seed lecture, planar: the same two fingers on a free-floating object (no external wrench) with a
# minimum normal force of 1 N: the grasp forces are purely internal (in null(G)) and non-zero.
external_wrench: [0, 0, 0]
min_normal_force: 1.0
contacts:
  - {position: [0.05, 0], normal: [-1, 0], model: point_friction, friction: 0.5}
  - {position: [-0.05, 0], normal: [1, 0], model: point_friction, friction: 0.5}
