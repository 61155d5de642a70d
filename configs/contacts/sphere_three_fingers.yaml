# Three hard fingers on a sphere of radius 5 cm, 120 degrees apart in the equatorial plane, holding
# its 0.5 kg weight (4.9 N along -z). In force closure.
center_of_mass: [0, 0, 0]
cone_edges: 8
external_wrench: [0, 0, -4.905, 0, 0, 0]
min_normal_force: 0.0
contacts:
  - {position: [0.05, 0.0, 0.0], normal: [-1.0, 0.0, 0.0], model: point_friction, friction: 0.5}
  - {position: [-0.025, 0.04330127018922193, 0.0], normal: [0.5, -0.8660254037844386, 0.0], model: point_friction, friction: 0.5}
  - {position: [-0.025, -0.04330127018922193, 0.0], normal: [0.5, 0.8660254037844386, 0.0], model: point_friction, friction: 0.5}
