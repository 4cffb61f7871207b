<?xml version="1.0" encoding="utf-8"?>
<!-- Timing model for benches/anchors: UAV alone (assets/urdf/s1000_body.urdf, physics
     only, no visuals). Loaded with a JointModelFreeFlyer root. -->
<robot name="uav">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.40" ixy="0" ixz="0" iyy="0.37" iyz="0" izz="0.65"/>
    </inertial>
  </link>
</robot>
