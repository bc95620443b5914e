<?xml version="1.0"?>
<!--
  HRP-2-like humanoid for motopt, written by robots/make_models.py (do not edit by hand).
  Not the real HRP-2 CAD model (not public): published figures of HRP-2 plus estimates, each
  documented in robots/README.md.
  Frames: x forward, y left, z up. Root link BODY = waist. At q = 0 the robot stands straight, legs
  and arms hanging straight down. Foot frame (LEG_LINK5) at the ankle; sole plane 0.105 m below it.
  Units: m, kg, kg m^2, rad, rad/s, N m. damping = viscous uv (unknown in the paper: 0),
  friction = dry ud (estimate).  Actuator data: hrp2.actuators.toml.
-->
<robot name="HRP2">

  <!-- ===== materials (drawing only) ===== -->
  <material name="trunk"><color rgba="0.72 0.74 0.78 1"/></material>
  <material name="head"><color rgba="0.9 0.9 0.92 1"/></material>
  <material name="bracket"><color rgba="0.35 0.35 0.4 1"/></material>
  <material name="right_leg"><color rgba="0.8 0.36 0.3 1"/></material>
  <material name="left_leg"><color rgba="0.3 0.5 0.82 1"/></material>
  <material name="right_arm"><color rgba="0.88 0.6 0.3 1"/></material>
  <material name="left_arm"><color rgba="0.35 0.7 0.55 1"/></material>

  <!-- ===== waist ===== -->
  <!-- waist: hip-yaw motors, pelvis frame, batteries (11 kg) -->
  <link name="BODY">
    <inertial>
      <origin xyz="-0.01 0 0.12" rpy="0 0 0"/>
      <mass value="11"/>
      <inertia ixx="0.123933" ixy="0" ixz="0" iyy="0.106333" iyz="0" izz="0.106333"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.22 0.26 0.26"/></geometry>
      <material name="trunk"/>
    </visual>
  </link>

  <!-- ===== RLEG ===== -->
  <!-- hip yaw: [-45, 30] deg, 200 deg/s, ratio 384 -->
  <joint name="RLEG_JOINT0" type="revolute">
    <parent link="BODY"/>
    <child link="RLEG_LINK0"/>
    <origin xyz="0 -0.095 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.523599" velocity="3.49066" effort="104.832"/>
    <dynamics damping="0" friction="1.536"/>
  </joint>
  <!-- hip yaw-roll bracket (0.5 kg) -->
  <link name="RLEG_LINK0">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- hip roll: [-35, 20] deg, 220 deg/s, ratio 240 -->
  <joint name="RLEG_JOINT1" type="revolute">
    <parent link="RLEG_LINK0"/>
    <child link="RLEG_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.610865" upper="0.349066" velocity="3.83972" effort="174.72"/>
    <dynamics damping="0" friction="1.68"/>
  </joint>
  <!-- hip roll-pitch cross, hip roll motor (0.5 kg) -->
  <link name="RLEG_LINK1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- hip pitch: [-125, 42] deg, 250 deg/s, ratio 180 -->
  <joint name="RLEG_JOINT2" type="revolute">
    <parent link="RLEG_LINK1"/>
    <child link="RLEG_LINK2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18166" upper="0.733038" velocity="4.36332" effort="270.27"/>
    <dynamics damping="0" friction="1.26"/>
  </joint>
  <!-- thigh: hip pitch and knee motors (3.7 kg) -->
  <link name="RLEG_LINK2">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0314808" ixy="0" ixz="0" iyy="0.0314808" iyz="0" izz="0.00746167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.3"/></geometry>
      <material name="right_leg"/>
    </visual>
  </link>
  <!-- knee: [-2, 150] deg, 230 deg/s, ratio 200 -->
  <joint name="RLEG_JOINT3" type="revolute">
    <parent link="RLEG_LINK2"/>
    <child link="RLEG_LINK3"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0349066" upper="2.61799" velocity="4.01426" effort="300.3"/>
    <dynamics damping="0" friction="1.4"/>
  </joint>
  <!-- shank: ankle motors (2.5 kg) -->
  <link name="RLEG_LINK3">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0208333" ixy="0" ixz="0" iyy="0.0208333" iyz="0" izz="0.00416667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
      <material name="right_leg"/>
    </visual>
  </link>
  <!-- ankle pitch: [-75, 42] deg, 290 deg/s, ratio 180 -->
  <joint name="RLEG_JOINT4" type="revolute">
    <parent link="RLEG_LINK3"/>
    <child link="RLEG_LINK4"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.309" upper="0.733038" velocity="5.06145" effort="270.27"/>
    <dynamics damping="0" friction="1.26"/>
  </joint>
  <!-- ankle pitch-roll cross (0.4 kg) -->
  <link name="RLEG_LINK4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000326667" ixy="0" ixz="0" iyy="0.000326667" iyz="0" izz="0.000326667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- ankle roll: [-20, 35] deg, 520 deg/s, ratio 100 -->
  <joint name="RLEG_JOINT5" type="revolute">
    <parent link="RLEG_LINK4"/>
    <child link="RLEG_LINK5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.610865" velocity="9.07571" effort="150.15"/>
    <dynamics damping="0" friction="0.7"/>
  </joint>
  <!-- foot: force sensor, sole plate (1.5 kg) -->
  <link name="RLEG_LINK5">
    <inertial>
      <origin xyz="0.015 -0.0125 -0.075" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00210312" ixy="0" ixz="0" iyy="0.0049625" iyz="0" izz="0.00616563"/>
    </inertial>
    <visual>
      <origin xyz="0.015 -0.0125 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.19 0.115 0.06"/></geometry>
      <material name="right_leg"/>
    </visual>
  </link>

  <!-- ===== LLEG ===== -->
  <!-- hip yaw: [-30, 45] deg, 200 deg/s, ratio 384 -->
  <joint name="LLEG_JOINT0" type="revolute">
    <parent link="BODY"/>
    <child link="LLEG_LINK0"/>
    <origin xyz="0 0.095 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="0.785398" velocity="3.49066" effort="104.832"/>
    <dynamics damping="0" friction="1.536"/>
  </joint>
  <!-- hip yaw-roll bracket (0.5 kg) -->
  <link name="LLEG_LINK0">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- hip roll: [-20, 35] deg, 220 deg/s, ratio 240 -->
  <joint name="LLEG_JOINT1" type="revolute">
    <parent link="LLEG_LINK0"/>
    <child link="LLEG_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.349066" upper="0.610865" velocity="3.83972" effort="174.72"/>
    <dynamics damping="0" friction="1.68"/>
  </joint>
  <!-- hip roll-pitch cross, hip roll motor (0.5 kg) -->
  <link name="LLEG_LINK1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- hip pitch: [-125, 42] deg, 250 deg/s, ratio 180 -->
  <joint name="LLEG_JOINT2" type="revolute">
    <parent link="LLEG_LINK1"/>
    <child link="LLEG_LINK2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18166" upper="0.733038" velocity="4.36332" effort="270.27"/>
    <dynamics damping="0" friction="1.26"/>
  </joint>
  <!-- thigh: hip pitch and knee motors (3.7 kg) -->
  <link name="LLEG_LINK2">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0314808" ixy="0" ixz="0" iyy="0.0314808" iyz="0" izz="0.00746167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.3"/></geometry>
      <material name="left_leg"/>
    </visual>
  </link>
  <!-- knee: [-2, 150] deg, 230 deg/s, ratio 200 -->
  <joint name="LLEG_JOINT3" type="revolute">
    <parent link="LLEG_LINK2"/>
    <child link="LLEG_LINK3"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0349066" upper="2.61799" velocity="4.01426" effort="300.3"/>
    <dynamics damping="0" friction="1.4"/>
  </joint>
  <!-- shank: ankle motors (2.5 kg) -->
  <link name="LLEG_LINK3">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0208333" ixy="0" ixz="0" iyy="0.0208333" iyz="0" izz="0.00416667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
      <material name="left_leg"/>
    </visual>
  </link>
  <!-- ankle pitch: [-75, 42] deg, 290 deg/s, ratio 180 -->
  <joint name="LLEG_JOINT4" type="revolute">
    <parent link="LLEG_LINK3"/>
    <child link="LLEG_LINK4"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.309" upper="0.733038" velocity="5.06145" effort="270.27"/>
    <dynamics damping="0" friction="1.26"/>
  </joint>
  <!-- ankle pitch-roll cross (0.4 kg) -->
  <link name="LLEG_LINK4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000326667" ixy="0" ixz="0" iyy="0.000326667" iyz="0" izz="0.000326667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- ankle roll: [-35, 20] deg, 520 deg/s, ratio 100 -->
  <joint name="LLEG_JOINT5" type="revolute">
    <parent link="LLEG_LINK4"/>
    <child link="LLEG_LINK5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.610865" upper="0.349066" velocity="9.07571" effort="150.15"/>
    <dynamics damping="0" friction="0.7"/>
  </joint>
  <!-- foot: force sensor, sole plate (1.5 kg) -->
  <link name="LLEG_LINK5">
    <inertial>
      <origin xyz="0.015 0.0125 -0.075" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00210312" ixy="0" ixz="0" iyy="0.0049625" iyz="0" izz="0.00616563"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0.0125 -0.075" rpy="0 0 0"/>
      <geometry><box size="0.19 0.115 0.06"/></geometry>
      <material name="left_leg"/>
    </visual>
  </link>

  <!-- ===== CHEST ===== -->
  <!-- chest yaw: [-45, 45] deg, 250 deg/s, ratio 208 -->
  <joint name="CHEST_JOINT0" type="revolute">
    <parent link="BODY"/>
    <child link="CHEST_LINK0"/>
    <origin xyz="0.032 0 0.351" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" velocity="4.36332" effort="151"/>
    <dynamics damping="0" friction="1.456"/>
  </joint>
  <!-- chest yaw-pitch bracket (0.5 kg) -->
  <link name="CHEST_LINK0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000416667" ixy="0" ixz="0" iyy="0.000416667" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.06"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- chest pitch: [-5, 60] deg, 140 deg/s, ratio 382 -->
  <joint name="CHEST_JOINT1" type="revolute">
    <parent link="CHEST_LINK0"/>
    <child link="CHEST_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.0872665" upper="1.0472" velocity="2.44346" effort="279"/>
    <dynamics damping="0" friction="2.674"/>
  </joint>
  <!-- chest: computers, backpack, chest motors (17 kg) -->
  <link name="CHEST_LINK1">
    <inertial>
      <origin xyz="-0.03 0 0.16" rpy="0 0 0"/>
      <mass value="17"/>
      <inertia ixx="0.347367" ixy="0" ixz="0" iyy="0.259533" iyz="0" izz="0.279367"/>
    </inertial>
    <visual>
      <origin xyz="-0.03 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.26 0.36 0.34"/></geometry>
      <material name="trunk"/>
    </visual>
  </link>

  <!-- ===== HEAD ===== -->
  <!-- head yaw: [-45, 45] deg, 390 deg/s, ratio 100 -->
  <joint name="HEAD_JOINT0" type="revolute">
    <parent link="CHEST_LINK1"/>
    <child link="HEAD_LINK0"/>
    <origin xyz="-0.007 0 0.297" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398" upper="0.785398" velocity="6.80678" effort="9.6"/>
    <dynamics damping="0" friction="0.2"/>
  </joint>
  <!-- neck yaw-pitch bracket (0.3 kg) -->
  <link name="HEAD_LINK0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000125" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- head pitch: [-30, 45] deg, 390 deg/s, ratio 100 -->
  <joint name="HEAD_JOINT1" type="revolute">
    <parent link="HEAD_LINK0"/>
    <child link="HEAD_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.523599" upper="0.785398" velocity="6.80678" effort="9.6"/>
    <dynamics damping="0" friction="0.2"/>
  </joint>
  <!-- head: cameras (2.2 kg) -->
  <link name="HEAD_LINK1">
    <inertial>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.0106333" ixy="0" ixz="0" iyy="0.0106333" iyz="0" izz="0.00938667"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.16 0.16 0.18"/></geometry>
      <material name="head"/>
    </visual>
  </link>

  <!-- ===== RARM ===== -->
  <!-- shoulder pitch: [-180, 60] deg, 240 deg/s, ratio 219 -->
  <joint name="RARM_JOINT0" type="revolute">
    <parent link="CHEST_LINK1"/>
    <child link="RARM_LINK0"/>
    <origin xyz="0.008 -0.25 0.18" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="1.0472" velocity="4.18879" effort="59.787"/>
    <dynamics damping="0" friction="0.876"/>
  </joint>
  <!-- shoulder pitch-roll bracket (0.5 kg) -->
  <link name="RARM_LINK0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- shoulder roll: [-95, 10] deg, 140 deg/s, ratio 231 -->
  <joint name="RARM_JOINT1" type="revolute">
    <parent link="RARM_LINK0"/>
    <child link="RARM_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.65806" upper="0.174533" velocity="2.44346" effort="63.063"/>
    <dynamics damping="0" friction="0.924"/>
  </joint>
  <!-- shoulder roll-yaw bracket (0.4 kg) -->
  <link name="RARM_LINK1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000326667" ixy="0" ixz="0" iyy="0.000326667" iyz="0" izz="0.000326667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- shoulder yaw: [-92, 92] deg, 240 deg/s, ratio 267 -->
  <joint name="RARM_JOINT2" type="revolute">
    <parent link="RARM_LINK1"/>
    <child link="RARM_LINK2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6057" upper="1.6057" velocity="4.18879" effort="72.891"/>
    <dynamics damping="0" friction="1.068"/>
  </joint>
  <!-- upper arm: elbow motor (1.5 kg) -->
  <link name="RARM_LINK2">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0086125" ixy="0" ixz="0" iyy="0.0086125" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.25"/></geometry>
      <material name="right_arm"/>
    </visual>
  </link>
  <!-- elbow: [-137, 2] deg, 130 deg/s, ratio 250 -->
  <joint name="RARM_JOINT3" type="revolute">
    <parent link="RARM_LINK2"/>
    <child link="RARM_LINK3"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3911" upper="0.0349066" velocity="2.26893" effort="68.25"/>
    <dynamics damping="0" friction="1"/>
  </joint>
  <!-- forearm: wrist motors (1 kg) -->
  <link name="RARM_LINK3">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00561667" ixy="0" ixz="0" iyy="0.00561667" iyz="0" izz="0.000816667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
      <material name="right_arm"/>
    </visual>
  </link>
  <!-- wrist yaw: [-92, 92] deg, 270 deg/s, ratio 145 -->
  <joint name="RARM_JOINT4" type="revolute">
    <parent link="RARM_LINK3"/>
    <child link="RARM_LINK4"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6057" upper="1.6057" velocity="4.71239" effort="7.6125"/>
    <dynamics damping="0" friction="0.29"/>
  </joint>
  <!-- wrist yaw-pitch bracket (0.3 kg) -->
  <link name="RARM_LINK4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000125" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- wrist pitch: [-92, 92] deg, 180 deg/s, ratio 350 -->
  <joint name="RARM_JOINT5" type="revolute">
    <parent link="RARM_LINK4"/>
    <child link="RARM_LINK5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6057" upper="1.6057" velocity="3.14159" effort="18.375"/>
    <dynamics damping="0" friction="0.7"/>
  </joint>
  <!-- hand (palm), gripper motor (0.5 kg) -->
  <link name="RARM_LINK5">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000520833" ixy="0" ixz="0" iyy="0.000754167" iyz="0" izz="0.000441667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.1"/></geometry>
      <material name="right_arm"/>
    </visual>
  </link>
  <!-- gripper: [-57, 57] deg, 330 deg/s, ratio 200 -->
  <joint name="RARM_JOINT6" type="revolute">
    <parent link="RARM_LINK5"/>
    <child link="RARM_LINK6"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.994838" upper="0.994838" velocity="5.75959" effort="10.5"/>
    <dynamics damping="0" friction="0.4"/>
  </joint>
  <!-- gripper finger (0.2 kg) -->
  <link name="RARM_LINK6">
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.000121667" iyz="0" izz="4.16667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.04 0.08"/></geometry>
      <material name="right_arm"/>
    </visual>
  </link>

  <!-- ===== LARM ===== -->
  <!-- shoulder pitch: [-180, 60] deg, 240 deg/s, ratio 219 -->
  <joint name="LARM_JOINT0" type="revolute">
    <parent link="CHEST_LINK1"/>
    <child link="LARM_LINK0"/>
    <origin xyz="0.008 0.25 0.18" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="1.0472" velocity="4.18879" effort="59.787"/>
    <dynamics damping="0" friction="0.876"/>
  </joint>
  <!-- shoulder pitch-roll bracket (0.5 kg) -->
  <link name="LARM_LINK0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000533333" ixy="0" ixz="0" iyy="0.000533333" iyz="0" izz="0.000533333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.08"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- shoulder roll: [-10, 95] deg, 140 deg/s, ratio 231 -->
  <joint name="LARM_JOINT1" type="revolute">
    <parent link="LARM_LINK0"/>
    <child link="LARM_LINK1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.174533" upper="1.65806" velocity="2.44346" effort="63.063"/>
    <dynamics damping="0" friction="0.924"/>
  </joint>
  <!-- shoulder roll-yaw bracket (0.4 kg) -->
  <link name="LARM_LINK1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000326667" ixy="0" ixz="0" iyy="0.000326667" iyz="0" izz="0.000326667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- shoulder yaw: [-92, 92] deg, 240 deg/s, ratio 267 -->
  <joint name="LARM_JOINT2" type="revolute">
    <parent link="LARM_LINK1"/>
    <child link="LARM_LINK2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6057" upper="1.6057" velocity="4.18879" effort="72.891"/>
    <dynamics damping="0" friction="1.068"/>
  </joint>
  <!-- upper arm: elbow motor (1.5 kg) -->
  <link name="LARM_LINK2">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0086125" ixy="0" ixz="0" iyy="0.0086125" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.25"/></geometry>
      <material name="left_arm"/>
    </visual>
  </link>
  <!-- elbow: [-137, 2] deg, 130 deg/s, ratio 250 -->
  <joint name="LARM_JOINT3" type="revolute">
    <parent link="LARM_LINK2"/>
    <child link="LARM_LINK3"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3911" upper="0.0349066" velocity="2.26893" effort="68.25"/>
    <dynamics damping="0" friction="1"/>
  </joint>
  <!-- forearm: wrist motors (1 kg) -->
  <link name="LARM_LINK3">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00561667" ixy="0" ixz="0" iyy="0.00561667" iyz="0" izz="0.000816667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.25"/></geometry>
      <material name="left_arm"/>
    </visual>
  </link>
  <!-- wrist yaw: [-92, 92] deg, 270 deg/s, ratio 145 -->
  <joint name="LARM_JOINT4" type="revolute">
    <parent link="LARM_LINK3"/>
    <child link="LARM_LINK4"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6057" upper="1.6057" velocity="4.71239" effort="7.6125"/>
    <dynamics damping="0" friction="0.29"/>
  </joint>
  <!-- wrist yaw-pitch bracket (0.3 kg) -->
  <link name="LARM_LINK4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000125" ixy="0" ixz="0" iyy="0.000125" iyz="0" izz="0.000125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
      <material name="bracket"/>
    </visual>
  </link>
  <!-- wrist pitch: [-92, 92] deg, 180 deg/s, ratio 350 -->
  <joint name="LARM_JOINT5" type="revolute">
    <parent link="LARM_LINK4"/>
    <child link="LARM_LINK5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6057" upper="1.6057" velocity="3.14159" effort="18.375"/>
    <dynamics damping="0" friction="0.7"/>
  </joint>
  <!-- hand (palm), gripper motor (0.5 kg) -->
  <link name="LARM_LINK5">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000520833" ixy="0" ixz="0" iyy="0.000754167" iyz="0" izz="0.000441667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><box size="0.09 0.05 0.1"/></geometry>
      <material name="left_arm"/>
    </visual>
  </link>
  <!-- gripper: [-57, 57] deg, 330 deg/s, ratio 200 -->
  <joint name="LARM_JOINT6" type="revolute">
    <parent link="LARM_LINK5"/>
    <child link="LARM_LINK6"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.994838" upper="0.994838" velocity="5.75959" effort="10.5"/>
    <dynamics damping="0" friction="0.4"/>
  </joint>
  <!-- gripper finger (0.2 kg) -->
  <link name="LARM_LINK6">
    <inertial>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000133333" ixy="0" ixz="0" iyy="0.000121667" iyz="0" izz="4.16667e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.04 0.08"/></geometry>
      <material name="left_arm"/>
    </visual>
  </link>
</robot>
