# The full sweep: both planners on every shipped scene with every hand (the Panda gripper, the
# Barrett-style, Allegro and Salisbury-style hands), 20 seeds each, physics on.
# graspplan bench configs/bench_scenes.yaml --out out/bench_scenes   (about 2 minutes on 2 cores once the grasp sets are cached)
extends: base.yaml
bench:
  planners: [grasp_rrt, ranked_rrtconnect]
  scenes:
    - {scene: tabletop_clutter, robot: panda_barrett, preshape: spherical}
    - {scene: tabletop_clutter, robot: panda_gripper, preshape: open}
    - {scene: shelf, robot: panda_barrett, preshape: spherical}
    - {scene: shelf, robot: panda_gripper, preshape: open}
    - {scene: narrow_bin, robot: panda_barrett, preshape: spherical}
    - {scene: narrow_bin, robot: panda_gripper, preshape: open}
    - {scene: tabletop_clutter, robot: panda_allegro, preshape: power}
    - {scene: shelf, robot: panda_allegro, preshape: power}
    - {scene: narrow_bin, robot: panda_allegro, preshape: power}
    - {scene: tabletop_clutter, robot: panda_salisbury, preshape: wide}
    - {scene: shelf, robot: panda_salisbury, preshape: wide}
    - {scene: narrow_bin, robot: panda_salisbury, preshape: wide}
  seeds: 20
  workers: 2
  validate: true
