# Defaults every experiment config extends. Units: m, rad, s.
scene: tabletop_clutter        # a shipped scene (envs/scenes/<name>.yaml) or a path to a scene file
planner:
  name: grasp_rrt              # or ranked_rrtconnect (ranked grasp set + IK + RRTConnect)
  grasp_rrt:
    p_grasp: 0.3               # share of iterations that are grasp steps
    aim: center                # approach the object centre: the hand closes around it
    random_roll: true          # a random hand roll about the approach axis per hypothesis
    min_epsilon: 0.02          # smallest accepted epsilon_l1 (unit-free); weaker grasps tended to slip in physics
  ranked_rrtconnect:
    approach_distance: 0.08    # pre-grasp stand-off along the approach [m]
ranking:
  weights: {quality: 1.0, clearance: 1.0, reachability: 1.0}
timing:
  control_rate_hz: 100
  velocity_scale: 0.5          # of the URDF limits
  acceleration_scale: 0.5      # of the robot spec's limits
  jerk_per_acceleration: 10.0  # jerk limit = 10/s x acceleration limit
lift_height: 0.1
seed: 0
time_limit: 5.0
outputs: {replay: true, validate: true}
