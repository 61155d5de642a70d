<?xml version="1.0"?>
<!-- A Barrett BH8-style three-finger hand written for graspplan, simple collision geometry.
     Palm: cylinder 0.085 m across, 0.07 m high; the palm surface is at z = 0.07 in bh_palm.
     Fingers: knuckle 0.015 m, proximal 0.07 m, distal 0.055 m (+ capsule tip), about 0.15 m long.
     Finger 3 is fixed to the palm; fingers 1 and 2 turn about the palm normal by the spread joint
     (0..pi, finger 2 mirrored). Each finger flexes 0..140 deg; its distal joint is coupled to the
     proximal one by the ratio 48/140 (BH8 ranges: inner link 140 deg, outer link 48 deg), and finger 2's
     spread to finger 1's: the <mimic> tags below, which the robot specs' hand actuators repeat
     (pybullet ignores mimic tags). Knuckle frames: x = closing direction, y = flexion axis, z up.
     Limits after the BH8-280: about 15 N active fingertip force, so 2 N m at the proximal joint
     (0.13 m to the fingertip) and 1 N m at the distal one; a finger closes its 140 deg in about
     1.2 s (2.0 rad/s proximal, 0.7 rad/s distal, the 48/140 coupling). -->
<robot name="barrett_bh8">
  <material name="bh_dark"><color rgba="0.25 0.25 0.28 1"/></material>
  <link name="bh_palm">
    <inertial>
      <origin xyz="0 0 0.035"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035"/>
      <geometry><cylinder radius="0.0425" length="0.07"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><cylinder radius="0.0425" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="bh_f1_spread_joint" type="revolute">
    <parent link="bh_palm"/>
    <child link="bh_f1_knuckle"/>
    <origin xyz="0.025 0.025 0.07" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.141593" velocity="2.0" effort="2.0"/>
  </joint>
  <link name="bh_f1_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
    </collision>
  </link>
  <joint name="bh_f1_prox_joint" type="revolute">
    <parent link="bh_f1_knuckle"/>
    <child link="bh_f1_prox"/>
    <origin xyz="-0.02 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.443461" velocity="2.0" effort="2.0"/>
  </joint>
  <link name="bh_f1_prox">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.035"/>
      <mass value="0.08"/>
      <inertia ixx="4e-05" ixy="0" ixz="0" iyy="4e-05" iyz="0" izz="4e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="bh_f1_dist_joint" type="revolute">
    <parent link="bh_f1_prox"/>
    <child link="bh_f1_dist"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.837759" velocity="0.7" effort="1.0"/>
    <mimic joint="bh_f1_prox_joint" multiplier="0.342857"/>
  </joint>
  <link name="bh_f1_dist">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.0275"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
    </collision>
  </link>
  <joint name="bh_f2_spread_joint" type="revolute">
    <parent link="bh_palm"/>
    <child link="bh_f2_knuckle"/>
    <origin xyz="0.025 -0.025 0.07" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="3.141593" velocity="2.0" effort="2.0"/>
    <mimic joint="bh_f1_spread_joint" multiplier="1"/>
  </joint>
  <link name="bh_f2_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
    </collision>
  </link>
  <joint name="bh_f2_prox_joint" type="revolute">
    <parent link="bh_f2_knuckle"/>
    <child link="bh_f2_prox"/>
    <origin xyz="-0.02 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.443461" velocity="2.0" effort="2.0"/>
  </joint>
  <link name="bh_f2_prox">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.035"/>
      <mass value="0.08"/>
      <inertia ixx="4e-05" ixy="0" ixz="0" iyy="4e-05" iyz="0" izz="4e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="bh_f2_dist_joint" type="revolute">
    <parent link="bh_f2_prox"/>
    <child link="bh_f2_dist"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.837759" velocity="0.7" effort="1.0"/>
    <mimic joint="bh_f2_prox_joint" multiplier="0.342857"/>
  </joint>
  <link name="bh_f2_dist">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.0275"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
    </collision>
  </link>
  <joint name="bh_f3_mount" type="fixed">
    <parent link="bh_palm"/>
    <child link="bh_f3_knuckle"/>
    <origin xyz="-0.045 0 0.07" rpy="0 0 0"/>
  </joint>
  <link name="bh_f3_knuckle">
    <inertial>
      <origin xyz="0 0 0.0075"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0075"/>
      <geometry><box size="0.035 0.025 0.015"/></geometry>
    </collision>
  </link>
  <joint name="bh_f3_prox_joint" type="revolute">
    <parent link="bh_f3_knuckle"/>
    <child link="bh_f3_prox"/>
    <origin xyz="0 0 0.015" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.443461" velocity="2.0" effort="2.0"/>
  </joint>
  <link name="bh_f3_prox">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.035"/>
      <mass value="0.08"/>
      <inertia ixx="4e-05" ixy="0" ixz="0" iyy="4e-05" iyz="0" izz="4e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><capsule radius="0.0095" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="bh_f3_dist_joint" type="revolute">
    <parent link="bh_f3_prox"/>
    <child link="bh_f3_dist"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.837759" velocity="0.7" effort="1.0"/>
    <mimic joint="bh_f3_prox_joint" multiplier="0.342857"/>
  </joint>
  <link name="bh_f3_dist">
    <contact>
      <lateral_friction value="1.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0.0275"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
      <material name="bh_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.0275"/>
      <geometry><capsule radius="0.0085" length="0.055"/></geometry>
    </collision>
  </link>
</robot>
