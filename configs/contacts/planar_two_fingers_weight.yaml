# Seed lecture, planar: two fingers with friction (mu 0.5) squeeze a 10 cm wide object from opposite
# sides and hold its weight of 5 N. G is 3 x 4 of rank 3; the internal force is the squeeze
# (1, 0, 1, 0)/sqrt(2); each finger needs a normal force of 5 / (2 mu) = 5 N, not 2.5 N.
external_wrench: [0, -5, 0]
contacts:
  - {position: [0.05, 0], normal: [-1, 0], model: point_friction, friction: 0.5}
  - {position: [-0.05, 0], normal: [1, 0], model: point_friction, friction: 0.5}
