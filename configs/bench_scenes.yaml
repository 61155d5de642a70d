# The full sweep: both planners on every shipped scene with every Panda hand (the Panda gripper, the
# Barrett-style, Allegro and Salisbury-style hands) and with the UR5 carrying the three-finger hand
# (envs/robots/ur5_barrett.yaml, same base pose as the Panda), 20 seeds each, physics on.
# graspplan bench configs/bench_scenes.yaml --out out/bench_scenes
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
    - {scene: tabletop_clutter, robot: ur5_barrett, preshape: spherical}
    - {scene: shelf, robot: ur5_barrett, preshape: spherical}
    - {scene: narrow_bin, robot: ur5_barrett, preshape: spherical}
  seeds: 20
  workers: 2
  validate: true
physics:
  trials: 3        # per plan: the nominal verdict and two perturbed reruns (the robust hold rate)
