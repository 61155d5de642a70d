# Robot spec ur5_barrett: proposed by graspplan robot setup from the URDFs; every value below is
# derived, not measured. Check it with `graspplan robot check <this file>`, then edit what is wrong.
# Units: m, rad, s.
# Made with: graspplan robot setup
# example-robot-data:cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_joint_limited_robot.urdf
# --tip tool0 --hand envs/robots/barrett_hand.urdf --out envs/robots/ur5_barrett.yaml
name: ur5_barrett
# the arm URDF: root link 'world', tip (flange) link 'tool0'
urdf: {distribution: example-robot-data, path: cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_joint_limited_robot.urdf}
# the hand URDF, its root link fixed to parent_link at xyz [m] / rpy [rad] (URDF convention)
mount:
  hand_urdf: {file: barrett_hand.urdf}
  parent_link: tool0
  xyz: [0.0, 0.0, 0.0]
  rpy: [0.0, 0.0, 0.0]
  remove_links: []  # the arm's own end effector below the mount: nothing
# the arm's movable joints from the root to the tip, with their URDF limits
arm_joints:
  - shoulder_pan_joint   # revolute [-3.1416, 3.1416] rad, 3.15 rad/s
  - shoulder_lift_joint  # revolute [-3.1416, 3.1416] rad, 3.15 rad/s
  - elbow_joint          # revolute [-3.1416, 3.1416] rad, 3.15 rad/s
  - wrist_1_joint        # revolute [-3.1416, 3.1416] rad, 3.2 rad/s
  - wrist_2_joint        # revolute [-3.1416, 3.1416] rad, 3.2 rad/s
  - wrist_3_joint        # revolute [-3.1416, 3.1416] rad, 3.2 rad/s
# joint acceleration limits [rad/s^2, m/s^2] (URDFs have none)
acceleration_limits:
  # arm: ur5, Universal Robots' ur_moveit_config joint_limits.yaml (Universal_Robots_ROS2_Driver), the same
  # for every UR model: chosen conservatively there, the arm itself limits torques, not accelerations
  shoulder_pan_joint: 5.0
  shoulder_lift_joint: 5.0
  elbow_joint: 5.0
  wrist_1_joint: 5.0
  wrist_2_joint: 5.0
  wrist_3_joint: 5.0
  # hand joints: the default (5 rad/s^2, 1 m/s^2)
  bh_f1_spread_joint: 5.0  # revolute [0.0000, 3.1416] rad, 2 rad/s
  bh_f1_prox_joint: 5.0    # revolute [0.0000, 2.4435] rad, 2 rad/s
  bh_f1_dist_joint: 5.0    # revolute [0.0000, 0.8378] rad, 0.7 rad/s
  bh_f2_spread_joint: 5.0  # revolute [0.0000, 3.1416] rad, 2 rad/s
  bh_f2_prox_joint: 5.0    # revolute [0.0000, 2.4435] rad, 2 rad/s
  bh_f2_dist_joint: 5.0    # revolute [0.0000, 0.8378] rad, 0.7 rad/s
  bh_f3_prox_joint: 5.0    # revolute [0.0000, 2.4435] rad, 2 rad/s
  bh_f3_dist_joint: 5.0    # revolute [0.0000, 0.8378] rad, 0.7 rad/s
# home: the tcp 0.44 m in front of the shoulder and 0.16 m above it, approach pointing down, free of
# self-collision, every link above the base plane, the arm kept high, best conditioned (inverse kinematics)
arm_home: [-0.249571, -1.709349, 1.704095, -1.565536, -1.570798, 1.321229]
home_preshape: open
tool_frames:
  # tcp (grasp centre, z = approach direction): between the fingertips at the pinch pre-shape (their pads'
  # centroid), z from the nearest point of the palm's collision geometry towards it (within 10 deg of the
  # palm's +z axis: along it)
  tcp: {link: bh_palm, xyz: [0.00392, 0.0, 0.176534], rpy: [0.0, 0.0, 0.0]}
  # flange: the tip link
  flange: {link: tool0}
hand:
  name: barrett_bh8
  # the deepest link above every hand joint; the tcp is fixed to it
  palm_link: bh_palm
  # one actuator per hand joint that mimics no other; a <mimic> joint follows its leader by the
  # multiplier; limits: the joints' URDF ranges
  actuators:
    - name: bh_f1_spread_joint
      lower: 0.0
      upper: 3.141593
      joints: {bh_f1_spread_joint: 1.0, bh_f2_spread_joint: 1.0}
    - name: bh_f1_prox_joint
      lower: 0.0
      upper: 2.443461
      joints: {bh_f1_prox_joint: 1.0, bh_f1_dist_joint: 0.342857}
    - name: bh_f2_prox_joint
      lower: 0.0
      upper: 2.443461
      joints: {bh_f2_prox_joint: 1.0, bh_f2_dist_joint: 0.342857}
    - name: bh_f3_prox_joint
      lower: 0.0
      upper: 2.443461
      joints: {bh_f3_prox_joint: 1.0, bh_f3_dist_joint: 0.342857}
  # one finger per branch below the palm; closing: the actuators of its flexion joints (axes parallel
  # to its last joint), the sense that moves its fingertip towards the others; links: those they move
  fingers:
    - {name: bh_f1_knuckle, links: [bh_f1_prox, bh_f1_dist], closing: {bh_f1_prox_joint: 1.0}}
    - {name: bh_f2_knuckle, links: [bh_f2_prox, bh_f2_dist], closing: {bh_f2_prox_joint: 1.0}}
    - {name: bh_f3_knuckle, links: [bh_f3_prox, bh_f3_dist], closing: {bh_f3_prox_joint: 1.0}}
  preshapes:
    # u in actuator order: bh_f1_spread_joint, bh_f1_prox_joint, bh_f2_prox_joint, bh_f3_prox_joint
    open: [0.0, 0.0, 0.0, 0.0]   # flexion at the URDF zero pose (or the open end), other actuators at zero
    wide: [0.0, 0.0, 0.0, 0.0]   # flexion at the open end of its range
    pinch: [0.0, 0.31765, 0.31765, 0.31765]  # closed from open until the fingertips are half as spread out
    spherical: [1.047198, 0.0, 0.0, 0.0]  # open, spread: fingers closing from evenly spaced directions
# allowed-collision matrix: 64 link pairs are not checked (adjacent 32, default 0, always 0, never 32; 10000
# random configurations), cached in $GRASPPLAN_CACHE/acm (default ~/.cache/graspplan/acm)
