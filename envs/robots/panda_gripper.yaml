# Franka Emika Panda with its parallel-jaw gripper, from the URDF and meshes in pybullet_data.
name: panda_gripper
urdf: {package: pybullet_data, path: franka_panda/panda.urdf}
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
# Franka datasheet joint acceleration limits (rad/s^2); finger: a slow jaw (m/s^2).
acceleration_limits:
  panda_joint1: 15.0
  panda_joint2: 7.5
  panda_joint3: 10.0
  panda_joint4: 12.5
  panda_joint5: 15.0
  panda_joint6: 20.0
  panda_joint7: 20.0
  panda_finger_joint1: 1.0
  panda_finger_joint2: 1.0
arm_home: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
home_preshape: open
tool_frames:
  # grasp centre between the finger pads; z points from the palm towards the object
  tcp: {link: panda_hand, xyz: [0.0, 0.0, 0.105]}
  flange: {link: panda_link8}
hand:
  name: panda_gripper
  palm_link: panda_hand
  actuators:
    # u = opening of each jaw from the centre (m); panda_finger_joint2 mimics joint1 in the real robot
    - name: opening
      lower: 0.0
      upper: 0.04
      joints: {panda_finger_joint1: 1.0, panda_finger_joint2: 1.0}
  fingers:
    - {name: left, links: [panda_leftfinger], closing: {opening: -1.0}}
    - {name: right, links: [panda_rightfinger], closing: {opening: -1.0}}
  preshapes:
    open: [0.04]
    wide: [0.04]
    pinch: [0.015]
