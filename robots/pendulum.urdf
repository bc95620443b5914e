<?xml version="1.0"?>
<!--
  Simple pendulum test robot (robots/README.md). Root link `base` is fixed to the world.
  Joint `joint` about +y at the base origin; bob: 1 kg at (0, 0, -0.5) in the bob frame, hanging
  straight down at q = 0 (inertia about its COM 1e-6 kg m^2 on the diagonal: a ~point mass).
  Positive q swings the bob toward -x. Inverse dynamics: u = (m l^2 + 1e-6) qdd + m g l sin q.
-->
<robot name="pendulum">
  <!-- fixed base (its mass only enters the base wrench) -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="joint" type="revolute">
    <parent link="base"/>
    <child link="bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" velocity="10" effort="50"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- point-like bob, l = 0.5 m -->
  <link name="bob">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
</robot>
