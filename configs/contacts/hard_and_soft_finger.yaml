# Seed lecture: one point contact with friction and one soft finger on opposite sides: 7 components,
# rank 6, a one-dimensional internal-force space (the squeeze).
contacts:
  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: point_friction, friction: 0.5}
  - {position: [-0.05, 0, 0], normal: [1, 0, 0], model: soft_finger, friction: 0.5, torsional_friction: 0.01}
