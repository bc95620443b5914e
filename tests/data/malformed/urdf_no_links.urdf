<?xml version="1.0"?>
<!-- malformed_input_test: a robot without links -->
<robot name="empty">
</robot>
