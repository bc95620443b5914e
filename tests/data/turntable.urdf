<?xml version="1.0"?>
<!-- A 1-DoF rotor about the vertical axis: gravity does no work, so u = I q̈ exactly. The arm's
     mass is a point at x = 0.5 m (I = m r² + I_zz = 0.25 + 0.01 kg·m²; ixx = iyy = I_zz/2, a thin disc,
     play no part in a rotation about z). -->
<robot name="turntable">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="spin" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="20"/></joint>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0"/><mass value="1.0"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="tip_fixed" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
  <link name="tip"/>
</robot>
