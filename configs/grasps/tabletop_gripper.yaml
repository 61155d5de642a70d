# graspplan grasps configs/grasps/tabletop_gripper.yaml --out out/grasps
# The mug among clutter, grasped by the Panda's parallel-jaw gripper (pads as soft fingers).
scene: ../../envs/scenes/tabletop_clutter.yaml
robot: panda_gripper
synthesis:
  seed: 0
  n_normal: 96
  box_step: 0.02
  n_rolls: 4
  standoffs: [0.0]
  max_hypotheses: 1000
ranking:
  seed: 0
  weights: {quality: 1.0, clearance: 1.0, reachability: 1.0}
workers: 2
