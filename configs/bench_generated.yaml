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
# under $GRASPPLAN_CACHE/oracle (by scene content), so a rerun pays only for new scenes. Cost here
# (the shared 2-core machine, 6+ sessions, wall time 2-3x the CPU time; 17 Dec 2026, noisy): an
# oracle question is nearly all grasp synthesis of the large set (97-99%, profiled on four
# development scenes): 100-300 s of CPU for a scene the shortcut cannot answer (every infeasible
# one: its answer needs the whole large set), about 20 s for a feasible one the shortcut answers.
# Earlier development slices found 15 of 43 scenes feasible (fewer in bins: the hand collides with
# walls and neighbours for every grasp of the set); 20 feasible scenes per family and hand then means
# ~700 scenes checked (capped by max_seeds, 60 per entry: some bin entries may end short, the bench
# says so), about 450 of them infeasible at 100-300 s of CPU each: some 15 h on 2 idle workers the
# first time, more on a shared machine. The sweep is 960 runs of up to 10 s, each solved one replayed
# 10 times in physics (about 3 s of CPU each). Measured on the evaluation split (panda_gripper, one
# feasible scene per family, at most 3 seeds; load 1.5-4): 10 scenes checked in 15 min on 2 workers
# (12 s to 290 s each, 2 feasible), then 8 runs in 4.5 min. Grasp synthesis (so the oracle's cost)
# has been about 2x faster for the multi-finger hands and 1.3x for the gripper since 18 Dec 2026 (the
# same grasp sets); the figures above are from before.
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
