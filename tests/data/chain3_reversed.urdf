<?xml version="1.0"?>
<!-- chain3.urdf rooted at l3, reversed by hand. A reversed joint rotates about the negated axis at
     the old child's frame; the old parent's frame is then the translation −origin away, so each
     link' below carries its URDF inertia shifted by −origin of the joint above it in chain3. -->
<robot name="chain3_reversed">
  <link name="l3">
    <inertial><origin xyz="0.04 0.0 0.08"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0.0002" ixz="0.0" iyy="0.005" iyz="0.0" izz="0.002"/></inertial>
  </link>
  <joint name="j3" type="revolute"><parent link="l3"/><child link="l2p"/>
    <origin xyz="0 0 0"/><axis xyz="0 -0.6 -0.8"/><limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
  <link name="l2p">  <!-- l2 frame = l2p frame translated by −(0, 0.03, 0.3) -->
    <inertial><origin xyz="0.0 0.0 -0.15"/><mass value="1.2"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0004" iyy="0.011" iyz="0.0006" izz="0.003"/></inertial>
  </link>
  <joint name="j2" type="revolute"><parent link="l2p"/><child link="l1p"/>
    <origin xyz="0 -0.03 -0.3"/><axis xyz="-1 0 0"/><limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
  <link name="l1p">  <!-- l1 frame = l1p translated by −(0.05, 0, 0.4) -->
    <inertial><origin xyz="-0.03 -0.01 -0.2"/><mass value="1.5"/>
      <inertia ixx="0.015" ixy="0.0005" ixz="0.001" iyy="0.014" iyz="-0.0003" izz="0.004"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="l1p"/><child link="basep"/>
    <origin xyz="-0.05 0 -0.4"/><axis xyz="0 -1 0"/><limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
  <link name="basep">  <!-- base frame = basep translated by −(0, 0, 0.1) -->
    <inertial><origin xyz="0.01 0.02 -0.05"/><mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.002" izz="0.025"/></inertial>
  </link>
</robot>
