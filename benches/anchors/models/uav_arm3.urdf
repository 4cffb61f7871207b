<?xml version="1.0" encoding="utf-8"?>
<!-- Timing model for benches/anchors: UAV (assets/urdf/s1000_body.urdf) + planar 3-DOF
     arm (assets/urdf/arm_3dof.urdf) fixed 0.12 m below the UAV CoM, axes parallel to the
     body (mount_xyz_m of assets/scenarios/pick-place.toml). Physics only, no visuals.
     Loaded with a JointModelFreeFlyer root. -->
<robot name="uav_arm3">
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
  <link name="arm_mount">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="7.08e-5" ixy="0" ixz="0" iyy="8.54e-5" iyz="0" izz="5.21e-5"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" effort="6.0" velocity="3.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.1812" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="1.469e-3" ixy="0" ixz="0" iyy="1.469e-3" iyz="0" izz="6.8e-5"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="4.0" velocity="3.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 -0.1467" rpy="0 0 0"/>
      <mass value="0.27"/>
      <inertia ixx="8.15e-4" ixy="0" ixz="0" iyy="8.15e-4" iyz="0" izz="5.4e-5"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="2.0" velocity="3.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 -0.0847" rpy="0 0 0"/>
      <mass value="0.455"/>
      <inertia ixx="3.80e-4" ixy="0" ixz="0" iyy="3.80e-4" iyz="0" izz="2.05e-4"/>
    </inertial>
  </link>
  <joint name="gripper_joint" type="fixed">
    <parent link="link3"/>
    <child link="gripper_tip"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <link name="gripper_tip"/>
</robot>
