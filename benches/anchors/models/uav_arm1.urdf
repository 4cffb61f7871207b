<?xml version="1.0" encoding="utf-8"?>
<!-- Timing model for benches/anchors: UAV (assets/urdf/s1000_body.urdf) + 1-DOF arm
     (assets/urdf/arm_1dof.urdf) fixed 0.12 m below the UAV CoM, axes parallel to the
     body (mount_xyz_m of assets/scenarios/swing-1dof.toml). Physics only, no visuals.
     Loaded with a JointModelFreeFlyer root. -->
<robot name="uav_arm1">
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.40" ixy="0" ixz="0" iyy="0.37" iyz="0" izz="0.65"/>
    </inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <link name="arm_mount"/>
  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="20.0" velocity="3.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1.41e-3" ixy="0" ixz="0" iyy="1.41e-3" iyz="0" izz="5e-5"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link1"/>
    <child link="tip"/>
    <origin xyz="0 0 -0.13" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
