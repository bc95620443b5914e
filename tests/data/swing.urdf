<?xml version="1.0"?>
<!-- robots/planar2.urdf (a two-link arm in the x-z plane hanging along −z at q = 0, both joints
     about +y) with joint friction, for the sensitivity tests: dry friction ud (<dynamics friction>)
     and viscous uv (<dynamics damping>) on both joints, so every term of eq. (12) is in the
     criterion; and a `tip` frame at the end of link2. Actuators: robots/planar2.actuators.toml. -->
<robot name="swing">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" velocity="10" effort="100"/>
    <dynamics damping="0.8" friction="1.5"/></joint>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2"/><inertia ixx="0.166667" ixy="0" ixz="0" iyy="0.166667" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 -1"/><axis xyz="0 1 0"/><limit lower="-3.14159" upper="3.14159" velocity="10" effort="100"/>
    <dynamics damping="0.5" friction="1.0"/></joint>
  <link name="link2">
    <inertial><origin xyz="0 0 -0.4"/><mass value="1.5"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="tip_fixed" type="fixed"><parent link="link2"/><child link="tip"/><origin xyz="0 0 -0.8"/></joint>
  <link name="tip"/>
</robot>
