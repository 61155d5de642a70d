# Franka Emika Panda (URDF and meshes from pybullet_data) with the project's Salisbury-style
# (Stanford/JPL) three-finger hand (salisbury_hand.urdf) mounted on the flange in place of the
# Panda gripper. A new hand is a URDF plus a file like this one; no code.
name: panda_salisbury
urdf: {package: pybullet_data, path: franka_panda/panda.urdf}
mount:
  hand_urdf: {file: salisbury_hand.urdf}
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
  sal_f1_abd_joint: 5.0
  sal_f1_prox_joint: 5.0
  sal_f1_dist_joint: 5.0
  sal_f2_abd_joint: 5.0
  sal_f2_prox_joint: 5.0
  sal_f2_dist_joint: 5.0
  sal_f3_abd_joint: 5.0
  sal_f3_prox_joint: 5.0
  sal_f3_dist_joint: 5.0
arm_home: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
home_preshape: open
tool_frames:
  # grasp centre 0.045 m above the knuckles (z = 0.04), half way up the straight fingers (0.085 m
  # to the fingertip centres); z is the approach direction
  tcp: {link: sal_palm, xyz: [0.0, 0.0, 0.085]}
  flange: {link: panda_link8}
hand:
  name: salisbury
  palm_link: sal_palm
  # fully actuated: one actuator per joint, named after it (the URDF's effort limits apply)
  actuators:
    - {name: f1_abd, lower: -0.6, upper: 0.6, joints: {sal_f1_abd_joint: 1.0}}
    - {name: f1_prox, lower: -0.3, upper: 1.6, joints: {sal_f1_prox_joint: 1.0}}
    - {name: f1_dist, lower: 0.0, upper: 1.9, joints: {sal_f1_dist_joint: 1.0}}
    - {name: f2_abd, lower: -0.6, upper: 0.6, joints: {sal_f2_abd_joint: 1.0}}
    - {name: f2_prox, lower: -0.3, upper: 1.6, joints: {sal_f2_prox_joint: 1.0}}
    - {name: f2_dist, lower: 0.0, upper: 1.9, joints: {sal_f2_dist_joint: 1.0}}
    - {name: f3_abd, lower: -0.6, upper: 0.6, joints: {sal_f3_abd_joint: 1.0}}
    - {name: f3_prox, lower: -0.3, upper: 1.6, joints: {sal_f3_prox_joint: 1.0}}
    - {name: f3_dist, lower: 0.0, upper: 1.9, joints: {sal_f3_dist_joint: 1.0}}
  fingers:
    - {name: f1, links: [sal_f1_prox, sal_f1_dist, sal_f1_tip], closing: {f1_prox: 1.0, f1_dist: 1.0}}
    - {name: f2, links: [sal_f2_prox, sal_f2_dist, sal_f2_tip], closing: {f2_prox: 1.0, f2_dist: 1.0}}
    - {name: f3, links: [sal_f3_prox, sal_f3_dist, sal_f3_tip], closing: {f3_prox: 1.0, f3_dist: 1.0}}
  preshapes:
    # u in actuator order: f1 (abd, prox, dist), f2, f3 (rad); fingers 1 and 2 (at +y / -y) turn
    # away from each other with positive / negative abduction
    open: [0, 0, 0,  0, 0, 0,  0, 0, 0]                  # fingers straight, 1 and 2 opposite the thumb
    wide: [0, -0.3, 0,  0, -0.3, 0,  0, -0.3, 0]         # bent back: the widest aperture (0.09 m)
    spherical: [0.5, -0.3, 0,  -0.5, -0.3, 0,  0, -0.3, 0]  # wide, fingers 1 and 2 turned apart: a tripod
    pinch: [0, 0.3, 0.4,  0, 0.3, 0.4,  0, 0.3, 0.4]     # fingertips converging above the palm (precision)
