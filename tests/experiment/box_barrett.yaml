# Fast test experiment: the box on the table, three-finger hand.
extends: ../../configs/base.yaml
scene: box_on_table.yaml
robot: panda_barrett
# Searches end at a plan or after their iteration budget (seeds 0-5 plan within 61 Grasp-RRT and 16
# RRTConnect iterations), never at the clock: the time limit is one no run reaches, so a plan
# depends on the config and seed only, however loaded the machine is.
planner: {preshape: spherical, grasp_rrt: {max_iterations: 2000}, ranked_rrtconnect: {max_iterations: 2000}}
seed: 1
time_limit: 300.0
outputs: {replay: false, validate: false}
