<?xml version="1.0"?>
<!--
  Branched test robot (robots/README.md): root link `base` (fixed to the world), 8 revolute
  joints in three branches from the root (j1 -> {j2 -> j3, j4}; j5 -> j6 -> [fixed] tool; j7 -> j8),
  oblique unit axes, non-zero rpy origins, COMs off the joint axes, full inertia tensors, one fixed
  joint (tool_fixed: link `tool` with its own mass, to be merged into l6), dry friction and
  viscous damping on some joints.
-->
<robot name="tree">
  <!-- root -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.0208552" ixy="-0.0013962" ixz="0.0019947" iyy="0.0245874" iyz="0.0001075" izz="0.0295574"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="6" effort="80"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.05 0.02 0.15" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0291974" ixy="0.0017389" ixz="0.0006192" iyy="0.0251152" iyz="0.0029962" izz="0.0126874"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0.05 0.3" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2.2" velocity="7" effort="60"/>
    <dynamics damping="0.05" friction="0.3"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.1 -0.03 0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0098601" ixy="-0.0011749" ixz="-0.0004695" iyy="0.0132766" iyz="-0.0015411" izz="0.0088633"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.25 0 0" rpy="0 0.4 -0.3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="1.8" velocity="8" effort="40"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.08 0.02 -0.03" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.0044897" ixy="0.0006963" ixz="0.0004733" iyy="0.0051511" iyz="0.0002917" izz="0.0053592"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l1"/>
    <child link="l4"/>
    <origin xyz="-0.05 -0.1 0.25" rpy="-0.5 0 0.2"/>
    <axis xyz="0.48 0.6 0.64"/>
    <limit lower="-3" upper="1" velocity="5" effort="50"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="-0.04 -0.06 0.09" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0066572" ixy="0.0004317" ixz="-0.0009167" iyy="0.0051194" iyz="-0.0003482" izz="0.0072234"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="base"/>
    <child link="l5"/>
    <origin xyz="0 0.3 0" rpy="0.2 0.1 -0.6"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" velocity="6.5" effort="90"/>
    <dynamics damping="0.1" friction="0.5"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0 0.1 -0.2" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0196996" ixy="0.0022013" ixz="-7.63e-05" iyy="0.0179195" iyz="-0.004505" izz="0.0113809"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="0 0.15 -0.35" rpy="0 -0.3 0.5"/>
    <axis xyz="0.8 0 -0.6"/>
    <limit lower="-1.2" upper="2.6" velocity="7.5" effort="45"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="l6">
    <inertial>
      <origin xyz="0.03 0.06 -0.1" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0059365" ixy="0.0007459" ixz="0.0010615" iyy="0.0047207" iyz="-0.0003303" izz="0.0058428"/>
    </inertial>
  </link>
  <!-- fixed joint: the loader merges `tool` into l6 -->
  <joint name="tool_fixed" type="fixed">
    <parent link="l6"/>
    <child link="tool"/>
    <origin xyz="0.05 0.02 -0.15" rpy="0.4 -0.2 0.9"/>
  </joint>
  <!-- rigidly attached tool, own mass; inertia given in a rotated <inertial><origin rpy> -->
  <link name="tool">
    <inertial>
      <origin xyz="0.02 -0.01 -0.03" rpy="0.3 0.3 0.3"/>
      <mass value="0.3"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0006"/>
    </inertial>
  </link>
  <joint name="j7" type="revolute">
    <parent link="base"/>
    <child link="l7"/>
    <origin xyz="-0.2 -0.25 0.1" rpy="-0.3 0.6 0"/>
    <axis xyz="0 -0.6 0.8"/>
    <limit lower="-2.2" upper="2" velocity="5.5" effort="70"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="l7">
    <inertial>
      <origin xyz="-0.07 0 0.12" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0178336" ixy="0.00273" ixz="-0.0008918" iyy="0.0165598" iyz="0.0011238" izz="0.0116066"/>
    </inertial>
  </link>
  <joint name="j8" type="revolute">
    <parent link="l7"/>
    <child link="l8"/>
    <origin xyz="0 0 0.3" rpy="0 0 1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" velocity="9" effort="30"/>
    <dynamics damping="0" friction="0.2"/>
  </joint>
  <link name="l8">
    <inertial>
      <origin xyz="0.05 0.05 0.08" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.002897" ixy="0.0002821" ixz="-0.0003663" iyy="0.0024192" iyz="0.0004694" izz="0.0031838"/>
    </inertial>
  </link>
</robot>
