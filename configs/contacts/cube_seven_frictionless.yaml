# Seed lecture, form closure: seven frictionless contacts hold a 10 cm cube.
contacts:
  - {position: [-0.025, 0.0, 0.05], normal: [0, 0, -1], model: frictionless}
  - {position: [0.05, -0.025, -0.025], normal: [-1, 0, 0], model: frictionless}
  - {position: [0.025, -0.05, -0.025], normal: [0, 1, 0], model: frictionless}
  - {position: [0.025, 0.025, -0.05], normal: [0, 0, 1], model: frictionless}
  - {position: [-0.05, 0.025, 0.025], normal: [1, 0, 0], model: frictionless}
  - {position: [-0.025, 0.05, -0.025], normal: [0, -1, 0], model: frictionless}
  - {position: [0.025, -0.025, -0.05], normal: [0, 0, 1], model: frictionless}
