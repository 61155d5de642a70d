# Seed lecture, form closure: six frictionless contacts never hold a cube (six vectors cannot
# positively span the 6D wrench space); here one on the centre of each face.
contacts:
  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: frictionless}
  - {position: [-0.05, 0, 0], normal: [1, 0, 0], model: frictionless}
  - {position: [0, 0.05, 0], normal: [0, -1, 0], model: frictionless}
  - {position: [0, -0.05, 0], normal: [0, 1, 0], model: frictionless}
  - {position: [0, 0, 0.05], normal: [0, 0, -1], model: frictionless}
  - {position: [0, 0, -0.05], normal: [0, 0, 1], model: frictionless}
