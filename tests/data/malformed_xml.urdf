<?xml version="1.0"?>
<!-- Malformed XML (model_test, cli_dynamics_test): the <link> element is never closed. -->
<robot name="malformed_xml">
  <link name="base">
</robot>
