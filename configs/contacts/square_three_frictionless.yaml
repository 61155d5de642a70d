# Seed lecture, form closure: three frictionless contacts never hold a planar square (three vectors
# cannot positively span the 3D planar wrench space).
contacts:
  - {position: [-0.05, 0.025], normal: [1, 0], model: frictionless}
  - {position: [0.05, -0.025], normal: [-1, 0], model: frictionless}
  - {position: [0.025, -0.05], normal: [0, 1], model: frictionless}
