<?xml version="1.0"?>
<!-- One link and no joints: a robot with 0 degrees of freedom (its base wrench is its weight). -->
<robot name="zero_dof">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
</robot>
