# Franka Emika Panda (URDF and meshes from pybullet_data) with the project's Barrett BH8-style
# three-finger hand (barrett_hand.urdf) mounted on the flange in place of the Panda gripper.
name: panda_barrett
urdf: {package: pybullet_data, path: franka_panda/panda.urdf}
mount:
  hand_urdf: {file: barrett_hand.urdf}
  parent_link: panda_link8
  rpy: [0.0, 0.0, -0.785398]   # same orientation as the Panda gripper on the flange
  remove_links: [panda_hand, panda_leftfinger, panda_rightfinger, panda_grasptarget]
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
# Franka datasheet joint acceleration limits (rad/s^2); hand joints: modest finger motion (rad/s^2).
acceleration_limits:
  panda_joint1: 15.0
  panda_joint2: 7.5
  panda_joint3: 10.0
  panda_joint4: 12.5
  panda_joint5: 15.0
  panda_joint6: 20.0
  panda_joint7: 20.0
  bh_f1_spread_joint: 5.0
  bh_f1_prox_joint: 5.0
  bh_f1_dist_joint: 5.0
  bh_f2_spread_joint: 5.0
  bh_f2_prox_joint: 5.0
  bh_f2_dist_joint: 5.0
  bh_f3_prox_joint: 5.0
  bh_f3_dist_joint: 5.0
arm_home: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
home_preshape: open
tool_frames:
  # grasp centre 0.05 m above the palm surface (z = 0.07); z is the approach direction
  tcp: {link: bh_palm, xyz: [0.0, 0.0, 0.12]}
  flange: {link: panda_link8}
hand:
  name: barrett_bh8
  palm_link: bh_palm
  actuators:
    # spread turns fingers 1 and 2 about the palm normal in opposite senses (finger 2's axis is -z)
    - name: spread
      lower: 0.0
      upper: 3.141592
      joints: {bh_f1_spread_joint: 1.0, bh_f2_spread_joint: 1.0}
    # flexion: proximal joint = u, distal joint = (48/140) u, the BH8's inner/outer link ranges
    - name: f1_flex
      lower: 0.0
      upper: 2.443461
      joints: {bh_f1_prox_joint: 1.0, bh_f1_dist_joint: 0.342857}
    - name: f2_flex
      lower: 0.0
      upper: 2.443461
      joints: {bh_f2_prox_joint: 1.0, bh_f2_dist_joint: 0.342857}
    - name: f3_flex
      lower: 0.0
      upper: 2.443461
      joints: {bh_f3_prox_joint: 1.0, bh_f3_dist_joint: 0.342857}
  fingers:
    - {name: f1, links: [bh_f1_prox, bh_f1_dist], closing: {f1_flex: 1.0}}
    - {name: f2, links: [bh_f2_prox, bh_f2_dist], closing: {f2_flex: 1.0}}
    - {name: f3, links: [bh_f3_prox, bh_f3_dist], closing: {f3_flex: 1.0}}
  preshapes:
    # u = [spread, f1_flex, f2_flex, f3_flex] (rad)
    open: [0.0, 0.0, 0.0, 0.0]          # fingers straight, 1 and 2 opposite 3 (cylindrical)
    wide: [0.0, 0.0, 0.0, 0.0]          # fingers straight: the widest aperture (0.09 m)
    spherical: [1.047198, 0.0, 0.0, 0.0]  # three fingers 120 deg apart
    pinch: [0.0, 0.2, 0.2, 0.2]         # fingertips converging above the palm (precision)
