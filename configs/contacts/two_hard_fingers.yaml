# Seed lecture: two hard fingers where the soft ones were: not in force closure, since nothing
# resists the torque about the line through the contacts (rank 5).
contacts:
  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: point_friction, friction: 0.5}
  - {position: [-0.05, 0, 0], normal: [1, 0, 0], model: point_friction, friction: 0.5}
