# Seed lecture: two soft fingers on opposite sides: 8 components, two internal-force basis vectors
# (the squeeze and the opposed torsion), in force closure.
contacts:
  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: soft_finger, friction: 0.5, torsional_friction: 0.01}
  - {position: [-0.05, 0, 0], normal: [1, 0, 0], model: soft_finger, friction: 0.5, torsional_friction: 0.01}
