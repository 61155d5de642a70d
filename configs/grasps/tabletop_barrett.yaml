# graspplan grasps configs/grasps/tabletop_barrett.yaml --out out/grasps
# The mug among clutter, grasped by the three-finger hand.
scene: ../../envs/scenes/tabletop_clutter.yaml
robot: panda_barrett
synthesis:
  seed: 0
  n_normal: 96          # area-weighted surface-normal approach rays
  box_step: 0.02        # bounding-box rays every 2 cm (OpenRAVE style)
  n_rolls: 4
  standoffs: [0.0, 0.01]
  max_hypotheses: 1000
ranking:
  seed: 0
  weights: {quality: 1.0, clearance: 1.0, reachability: 1.0}
  clearance_scale: 0.05
workers: 2
