# Franka Emika Panda (pybullet_data) with the Wonik Allegro right hand (four fingers, 16 joints) from
# the example-robot-data distribution, mounted on the flange by the bottom of its palm.
name: panda_allegro
urdf: {package: pybullet_data, path: franka_panda/panda.urdf}
mount:
  hand_urdf:
    distribution: example-robot-data
    path: cmeel.prefix/share/example-robot-data/robots/allegro_hand_description/urdf/allegro_right_hand.urdf
  parent_link: panda_link8
  xyz: [0.0, 0.0, 0.095]        # the palm box reaches 0.095 m below palm_link
  rpy: [0.0, 0.0, -0.785398]
  remove_links: [panda_hand, panda_leftfinger, panda_rightfinger, panda_grasptarget]
  # The hand URDF damps its joints by 3-10 N m s/rad on links of ~1e-6 kg m^2: at a 240 Hz step a
  # physics engine integrating that explicitly (pybullet) oscillates the whole arm. No damping.
  hand_joint_damping: 0.0
arm_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
acceleration_limits:
  panda_joint1: 15.0
  panda_joint2: 7.5
  panda_joint3: 10.0
  panda_joint4: 12.5
  panda_joint5: 15.0
  panda_joint6: 20.0
  panda_joint7: 20.0
  joint_0.0: 10.0
  joint_1.0: 10.0
  joint_2.0: 10.0
  joint_3.0: 10.0
  joint_4.0: 10.0
  joint_5.0: 10.0
  joint_6.0: 10.0
  joint_7.0: 10.0
  joint_8.0: 10.0
  joint_9.0: 10.0
  joint_10.0: 10.0
  joint_11.0: 10.0
  joint_12.0: 10.0
  joint_13.0: 10.0
  joint_14.0: 10.0
  joint_15.0: 10.0
arm_home: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
home_preshape: open
tool_frames:
  # grasp centre: 5 cm in front of the palm (palm_link +x is the palm normal) and 3 cm up the
  # fingers (they rise from z = 0.015), where a power grasp holds an object between the curled
  # fingers and the thumb coming up from below; z = approach direction = palm normal
  tcp: {link: palm_link, xyz: [0.05, 0.0, 0.03], rpy: [0.0, 1.570796, 0.0]}
  flange: {link: panda_link8}
hand:
  name: allegro_right
  palm_link: palm_link
  # fully actuated: one actuator per joint, named after it. effort: 0.7 N m, the Allegro Hand
  # datasheet's joint torque (Wonik Robotics; the URDF's 15 N m is no motor of this hand)
  actuators:
    - {name: index_twist, lower: -0.47, upper: 0.47, joints: {joint_0.0: 1.0}, effort: 0.7}
    - {name: index_flex1, lower: -0.196, upper: 1.61, joints: {joint_1.0: 1.0}, effort: 0.7}
    - {name: index_flex2, lower: -0.174, upper: 1.709, joints: {joint_2.0: 1.0}, effort: 0.7}
    - {name: index_flex3, lower: -0.227, upper: 1.618, joints: {joint_3.0: 1.0}, effort: 0.7}
    - {name: middle_twist, lower: -0.47, upper: 0.47, joints: {joint_4.0: 1.0}, effort: 0.7}
    - {name: middle_flex1, lower: -0.196, upper: 1.61, joints: {joint_5.0: 1.0}, effort: 0.7}
    - {name: middle_flex2, lower: -0.174, upper: 1.709, joints: {joint_6.0: 1.0}, effort: 0.7}
    - {name: middle_flex3, lower: -0.227, upper: 1.618, joints: {joint_7.0: 1.0}, effort: 0.7}
    - {name: ring_twist, lower: -0.47, upper: 0.47, joints: {joint_8.0: 1.0}, effort: 0.7}
    - {name: ring_flex1, lower: -0.196, upper: 1.61, joints: {joint_9.0: 1.0}, effort: 0.7}
    - {name: ring_flex2, lower: -0.174, upper: 1.709, joints: {joint_10.0: 1.0}, effort: 0.7}
    - {name: ring_flex3, lower: -0.227, upper: 1.618, joints: {joint_11.0: 1.0}, effort: 0.7}
    - {name: thumb_oppose, lower: 0.263, upper: 1.396, joints: {joint_12.0: 1.0}, effort: 0.7}
    - {name: thumb_twist, lower: -0.105, upper: 1.163, joints: {joint_13.0: 1.0}, effort: 0.7}
    - {name: thumb_flex1, lower: -0.189, upper: 1.644, joints: {joint_14.0: 1.0}, effort: 0.7}
    - {name: thumb_flex2, lower: -0.162, upper: 1.719, joints: {joint_15.0: 1.0}, effort: 0.7}
  fingers:
    - {name: index, links: [link_1.0, link_2.0, link_3.0, link_3.0_tip],
       closing: {index_flex1: 1.0, index_flex2: 1.0, index_flex3: 1.0}}
    - {name: middle, links: [link_5.0, link_6.0, link_7.0, link_7.0_tip],
       closing: {middle_flex1: 1.0, middle_flex2: 1.0, middle_flex3: 1.0}}
    - {name: ring, links: [link_9.0, link_10.0, link_11.0, link_11.0_tip],
       closing: {ring_flex1: 1.0, ring_flex2: 1.0, ring_flex3: 1.0}}
    - {name: thumb, links: [link_14.0, link_15.0, link_15.0_tip],
       closing: {thumb_flex1: 1.0, thumb_flex2: 1.0}}
  preshapes:
    # u in actuator order: index (twist, flex1-3), middle, ring, thumb (oppose, twist, flex1, flex2)
    open: [0, 0, 0, 0,  0, 0, 0, 0,  0, 0, 0, 0,  1.2, 0.4, 0, 0]
    wide: [-0.2, 0, 0, 0,  0, 0, 0, 0,  0.2, 0, 0, 0,  1.2, 0.4, -0.15, -0.15]
    pinch: [0, 0.3, 0.3, 0.3,  0, 1.2, 1.2, 1.2,  0, 1.2, 1.2, 1.2,  1.3, 0.6, 0.2, 0.2]
    # power grasp: fingers straight, the thumb opposed and half raised toward them, so nothing
    # sticks out along the approach beyond the palm (the open thumb reaches 12 cm forward)
    power: [0, 0, 0, 0,  0, 0, 0, 0,  0, 0, 0, 0,  1.2, 0.4, 0.5, 0.3]
    # precision (tripod): thumb, index and middle fingertips around a point in front of the palm,
    # the ring finger folded out of the way
    precision: [0, 0.3, 0.2, 0.2,  0, 0.3, 0.2, 0.2,  0, 1.2, 1.2, 1.2,  1.3, 0.6, 0.3, 0.2]
  # Closing synergies (GraspIt!'s eigengrasps): a precision grasp closes the fingertips of thumb,
  # index and middle together, mostly at the knuckles so the tips meet (the ring finger stays);
  # a pinch closes thumb and index only. Power grasps close each finger's joints alike (its own
  # closing direction), wrapping the fingers around the object.
  synergies:
    tripod: {index_flex1: 1.0, index_flex2: 0.4, index_flex3: 0.2, middle_flex1: 1.0, middle_flex2: 0.4,
             middle_flex3: 0.2, thumb_flex1: 0.6, thumb_flex2: 0.3}
    pinch: {index_flex1: 1.0, index_flex2: 0.4, index_flex3: 0.2, thumb_flex1: 0.6, thumb_flex2: 0.3}
  preshape_synergies: {precision: tripod, pinch: pinch}
