<?xml version="1.0"?>
<!-- malformed_input_test: joint1 friction nan -->
<robot name="planar2">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="10" effort="100"/><dynamics damping="0" friction="nan"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2"/><inertia ixx="0.17" ixy="0" ixz="0" iyy="0.17" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 -1"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="10" effort="100"/><dynamics damping="0" friction="0"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 -0.4"/><mass value="1.5"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.0001"/></inertial>
  </link>
</robot>
