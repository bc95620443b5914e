<?xml version="1.0"?>
<!--
  Two-link planar arm in the x-z plane (robots/README.md). Root link `base` fixed to the world.
  joint1 at the base origin, joint2 at (0, 0, -l1) in link1; both about +y. At q = 0 both links
  hang along -z. l1 = 1.0, l2 = 0.8, m1 = 2.0, m2 = 1.5, COMs at half length (lc1 = 0.5,
  lc2 = 0.4), thin-rod inertias about the COM: I1 = m1 l1^2/12 = 0.166667, I2 = m2 l2^2/12 = 0.08
  about x and y; 1e-4 about the rod axis z.
-->
<robot name="planar2">
  <!-- fixed base (its mass only enters the base wrench) -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" velocity="10" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rod l1 = 1.0 m along -z -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.166667" ixy="0" ixz="0" iyy="0.166667" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" velocity="10" effort="100"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rod l2 = 0.8 m along -z -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.4" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
