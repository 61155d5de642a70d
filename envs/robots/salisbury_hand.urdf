<?xml version="1.0"?>
<!-- A Salisbury-style (Stanford/JPL) three-finger hand written for graspplan, simple collision geometry.

     Structure, after the Stanford/JPL hand (J. K. Salisbury, "Kinematic and force analysis of articulated
     hands", PhD thesis, Stanford 1982; Salisbury and Craig, "Articulated hands: force control and kinematic
     issues", IJRR 1(1), 1982; Mason and Salisbury, "Robot Hands and the Mechanics of Manipulation", MIT
     Press 1985): three identical fingers of three revolute joints each, fully actuated (the real hand drives
     them by n + 1 = 4 tendons per finger; here one actuator per joint); two fingers side by side and one
     opposing them as a thumb; each finger's first joint turns it sideways about an axis perpendicular to,
     and through, its second joint; the second and third joints are parallel (flexion); rounded fingertips.

     Dimensions and ranges: the published hand is about the size of a human hand. The exact link lengths,
     palm layout and joint ranges of the Stanford/JPL hand could not be checked against the publications
     while this file was written, so every number below is graspplan's, chosen at that scale:
       proximal link (joint 2 to joint 3)        0.050 m
       distal link (joint 3 to fingertip centre)  0.035 m   = 0.050 / sqrt(2), the ratio at which a
                                                           two-link finger has an isotropic configuration
                                                           (its Jacobian's condition number 1; the design
                                                           criterion of Salisbury and Craig 1982)
       fingertip: sphere of radius 0.010 m (the real hand's rounded, padded tips)
       finger links: capsules of radius 0.009 m (proximal) and 0.008 m (distal)
       palm: box 0.08 x 0.08 x 0.03 m; the knuckles (joints 1 and 2) 0.01 m above its face (z = 0.04),
             fingers 1 and 2 at (+0.03, +-0.025), the thumb at (-0.03, 0)
       ranges: joint 1 (sideways) -0.6..0.6 rad, joint 2 -0.3..1.6 rad, joint 3 0..1.9 rad
     Limits, graspplan's: about 10 N at the fingertip with the finger straight (a fingertip force of the
     order the hand was built for), i.e. 1.0 N m at joints 1 and 2 (0.095 m to the fingertip centre) and 0.5 N m
     at joint 3 (0.045 m); 3 rad/s at every joint (a finger closes its range in about half a second).
     Frames: the palm's z axis is the palm normal (fingers point along +z when straight); each finger's
     knuckle frame has x along the direction it closes, y its flexion axis, z along the straight finger. -->
<robot name="salisbury_hand">
  <material name="sal_grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="sal_pad"><color rgba="0.15 0.15 0.15 1"/></material>
  <link name="sal_palm">
    <inertial>
      <origin xyz="0 0 0.015"/>
      <mass value="0.4"/>
      <inertia ixx="0.00024" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.00043"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015"/>
      <geometry><box size="0.08 0.08 0.03"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015"/>
      <geometry><box size="0.08 0.08 0.03"/></geometry>
    </collision>
  </link>
  <joint name="sal_f1_abd_joint" type="revolute">
    <parent link="sal_palm"/>
    <child link="sal_f1_knuckle"/>
    <origin xyz="0.03 0.025 0.04" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f1_knuckle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="6.45e-07" ixy="0" ixz="0" iyy="6.45e-07" iyz="0" izz="8.1e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.0095"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.0095"/></geometry>
    </collision>
  </link>
  <joint name="sal_f1_prox_joint" type="revolute">
    <parent link="sal_f1_knuckle"/>
    <child link="sal_f1_prox"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="1.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f1_prox">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.14e-06" ixy="0" ixz="0" iyy="9.14e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="sal_f1_dist_joint" type="revolute">
    <parent link="sal_f1_prox"/>
    <child link="sal_f1_dist"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.9" effort="0.5" velocity="3.0"/>
  </joint>
  <link name="sal_f1_dist">
    <inertial>
      <origin xyz="0 0 0.0175"/>
      <mass value="0.025"/>
      <inertia ixx="2.95e-06" ixy="0" ixz="0" iyy="2.95e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="sal_f1_tip_joint" type="fixed">
    <parent link="sal_f1_dist"/>
    <child link="sal_f1_tip"/>
    <origin xyz="0 0 0.035"/>
  </joint>
  <link name="sal_f1_tip">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="sal_pad"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="sal_f2_abd_joint" type="revolute">
    <parent link="sal_palm"/>
    <child link="sal_f2_knuckle"/>
    <origin xyz="0.03 -0.025 0.04" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f2_knuckle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="6.45e-07" ixy="0" ixz="0" iyy="6.45e-07" iyz="0" izz="8.1e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.0095"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.0095"/></geometry>
    </collision>
  </link>
  <joint name="sal_f2_prox_joint" type="revolute">
    <parent link="sal_f2_knuckle"/>
    <child link="sal_f2_prox"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="1.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f2_prox">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.14e-06" ixy="0" ixz="0" iyy="9.14e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="sal_f2_dist_joint" type="revolute">
    <parent link="sal_f2_prox"/>
    <child link="sal_f2_dist"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.9" effort="0.5" velocity="3.0"/>
  </joint>
  <link name="sal_f2_dist">
    <inertial>
      <origin xyz="0 0 0.0175"/>
      <mass value="0.025"/>
      <inertia ixx="2.95e-06" ixy="0" ixz="0" iyy="2.95e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="sal_f2_tip_joint" type="fixed">
    <parent link="sal_f2_dist"/>
    <child link="sal_f2_tip"/>
    <origin xyz="0 0 0.035"/>
  </joint>
  <link name="sal_f2_tip">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="sal_pad"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
  <joint name="sal_f3_abd_joint" type="revolute">
    <parent link="sal_palm"/>
    <child link="sal_f3_knuckle"/>
    <origin xyz="-0.03 0.0 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f3_knuckle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="6.45e-07" ixy="0" ixz="0" iyy="6.45e-07" iyz="0" izz="8.1e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.0095"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.0095"/></geometry>
    </collision>
  </link>
  <joint name="sal_f3_prox_joint" type="revolute">
    <parent link="sal_f3_knuckle"/>
    <child link="sal_f3_prox"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="1.6" effort="1.0" velocity="3.0"/>
  </joint>
  <link name="sal_f3_prox">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.04"/>
      <inertia ixx="9.14e-06" ixy="0" ixz="0" iyy="9.14e-06" iyz="0" izz="1.62e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><capsule radius="0.009" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="sal_f3_dist_joint" type="revolute">
    <parent link="sal_f3_prox"/>
    <child link="sal_f3_dist"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.9" effort="0.5" velocity="3.0"/>
  </joint>
  <link name="sal_f3_dist">
    <inertial>
      <origin xyz="0 0 0.0175"/>
      <mass value="0.025"/>
      <inertia ixx="2.95e-06" ixy="0" ixz="0" iyy="2.95e-06" iyz="0" izz="8e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
      <material name="sal_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0175"/>
      <geometry><capsule radius="0.008" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="sal_f3_tip_joint" type="fixed">
    <parent link="sal_f3_dist"/>
    <child link="sal_f3_tip"/>
    <origin xyz="0 0 0.035"/>
  </joint>
  <link name="sal_f3_tip">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <mass value="0.01"/>
      <inertia ixx="4e-07" ixy="0" ixz="0" iyy="4e-07" iyz="0" izz="4e-07"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="sal_pad"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>
</robot>
