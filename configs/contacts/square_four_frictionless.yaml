# Seed lecture, form closure: four frictionless contacts in a pinwheel hold a 10 cm planar square.
contacts:
  - {position: [-0.05, 0.025], normal: [1, 0], model: frictionless}
  - {position: [0.05, -0.025], normal: [-1, 0], model: frictionless}
  - {position: [0.025, -0.05], normal: [0, 1], model: frictionless}
  - {position: [-0.025, 0.05], normal: [0, -1], model: frictionless}
