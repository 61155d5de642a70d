# The UR5 with the three-finger hand on the shipped tabletop (the mug among clutter), same base pose
# as the Panda's. The search ends at a plan or after its iteration budget, never at the clock (the
# time limit is one no run reaches), so the plan depends on the config and seed only.
extends: ../../configs/base.yaml
scene: tabletop_clutter
robot: ur5_barrett
planner: {preshape: spherical, grasp_rrt: {max_iterations: 2000}}
seed: 0
time_limit: 300.0
outputs: {replay: false, validate: false}
