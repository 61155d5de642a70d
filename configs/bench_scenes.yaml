# The full sweep: both planners on every shipped scene with both Panda hands and with the UR5 carrying
# the three-finger hand (envs/robots/ur5_barrett.yaml, same base pose as the Panda), 20 seeds each, physics on.
# graspplan bench configs/bench_scenes.yaml --out out/bench_scenes   (about 2 minutes on 2 cores for the six Panda rows
# once the grasp sets are cached; the three UR5 rows add about half as much again)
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
    - {scene: tabletop_clutter, robot: ur5_barrett, preshape: spherical}
    - {scene: shelf, robot: ur5_barrett, preshape: spherical}
    - {scene: narrow_bin, robot: ur5_barrett, preshape: spherical}
  seeds: 20
  workers: 2
  validate: true
physics:
  trials: 3        # per plan: the nominal verdict and two perturbed reruns (the robust hold rate)
