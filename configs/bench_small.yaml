# A small sweep: both planners on the tabletop with the three-finger hand, 3 seeds.
# graspplan bench configs/bench_small.yaml --out out/bench
extends: tabletop_barrett.yaml
time_limit: 3.0
bench:
  planners: [grasp_rrt, ranked_rrtconnect]
  scenes:
    - {scene: tabletop_clutter, robot: panda_barrett}
  seeds: 3
  workers: 2
  validate: true
