# The generated benchmark (issue 10): for each hand, 20 scenes per family that the feasibility oracle
# finds feasible, from the EVALUATION split of the object pools (random_urdfs 500-999 and the named
# meshes: never tune on these; scripts/tests tune on the development split, see
# experiments/bench_generated.py --split development). Both planners, 2 seeds per scene, physics on,
# the 10 s budget of the issue's targets, one configuration for every scene: the only per-entry
# setting is the hand's pre-shape, the same for every scene of that hand (as in bench_scenes.yaml).
#
#   graspplan bench configs/bench_generated.yaml --out out/bench_generated
#
# The scenes are written to out/bench_generated/scenes/<robot>/; the oracle's answers are cached
# under $GRASPPLAN_CACHE/oracle (by scene content), so a rerun pays only for new scenes. Cost on the
# shared 2-core development machine, estimated from a slice (see the commit log): the oracle builds a
# large grasp set per scene and hand (minutes each on a loaded machine) and searches 30 s, about
# 240-400 scenes in all; the sweep itself is 960 runs of up to 10 s plus a physics replay each.
# Expect the better part of a day on 2 cores the first time, and about 3-4 hours once the oracle's
# answers and the grasp sets are cached.
extends: base.yaml
time_limit: 10.0
physics:
  trials: 10       # per plan: the nominal verdict (hold_rate) and nine perturbed reruns (robust_hold_rate)
bench:
  planners: [grasp_rrt, ranked_rrtconnect]
  seeds: 2
  workers: 2
  validate: true
  oracle: {time_limit: 30.0, max_validations: 6}   # and its large grasp set (OracleConfig's default)
  scenes:
    - {generate: tabletop, split: evaluation, count: 20, robot: panda_gripper, preshape: open}
    - {generate: shelf, split: evaluation, count: 20, robot: panda_gripper, preshape: open}
    - {generate: bin, split: evaluation, count: 20, robot: panda_gripper, preshape: open}
    - {generate: wall, split: evaluation, count: 20, robot: panda_gripper, preshape: open}
    - {generate: tabletop, split: evaluation, count: 20, robot: panda_barrett, preshape: spherical}
    - {generate: shelf, split: evaluation, count: 20, robot: panda_barrett, preshape: spherical}
    - {generate: bin, split: evaluation, count: 20, robot: panda_barrett, preshape: spherical}
    - {generate: wall, split: evaluation, count: 20, robot: panda_barrett, preshape: spherical}
    - {generate: tabletop, split: evaluation, count: 20, robot: panda_allegro, preshape: open}
    - {generate: shelf, split: evaluation, count: 20, robot: panda_allegro, preshape: open}
    - {generate: bin, split: evaluation, count: 20, robot: panda_allegro, preshape: open}
    - {generate: wall, split: evaluation, count: 20, robot: panda_allegro, preshape: open}
