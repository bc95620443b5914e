<?xml version="1.0"?>
<!-- malformed_input_test: a valid 0-DoF robot (one link): dynamics prints empty torque objects -->
<robot name="single">
  <link name="base">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
