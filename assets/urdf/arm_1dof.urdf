<?xml version="1.0" encoding="utf-8"?>
<!--
  arm_1dof.urdf: the paper's 1-DOF arm (section IV), a uniform rod on one revolute joint.

  Frames (DESIGN.md §3): the planar motion lives in the body y-z plane.
    arm_mount  root link, massless mounting frame. The simulator fixes it to the UAV body
               with its origin d = 0.12 m below the UAV CoM along body -z (DESIGN.md §5,
               set by the scenario/mount, not by this file) and its axes parallel to B.
               Its origin is joint 1's location. No <inertial> on purpose: it is massless
               (urdf-rs reads an absent inertial as mass 0).
    joint1     revolute, axis body +x. q measured from body -z, positive toward +y
               (rotating (0,0,-1) about +x by q gives (0, sin q, -cos q)). At q = 0 the
               rod hangs straight down along -z.
    link1      the rod, frame at joint 1, rod along its -z axis.
    tip        the rod's free end, 0.13 m below joint 1 along link1 -z (no mass).

  Rod: DESIGN.md §5: 1.0 kg uniform rod, 0.13 m, CoM 0.065 m from joint 1,
  I = 1.41e-3 kg m^2 about the CoM (m L^2 / 12 = 1.0 * 0.13^2 / 12 = 1.408e-3, rounded
  as in DESIGN.md §5).
  izz = 5e-5 kg m^2: estimate, 1/2 m r^2 of a solid rod of radius r = 0.01 m; the planar
  motion does not see it. Triangle inequality: ixx + iyy = 2.82e-3 >= izz,
  ixx + izz >= iyy, iyy + izz >= ixx: satisfied.
  Static gravity torque at most m g L/2 = 1.0 * 9.81 * 0.065 = 0.64 N m.
  Swing scenario (DESIGN.md §5): 0 to 65 deg (1.134 rad), peak rate about 0.45 rad/s:
  inside the limits below.
-->
<robot name="arm_1dof">
  <link name="arm_mount"/>

  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <!-- at the arm_mount origin (joint 1 location) -->
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <!-- body +x: DESIGN.md §3 -->
    <axis xyz="1 0 0"/>
    <!-- lower/upper -pi/2 .. +pi/2 rad (estimate: rod stays below the airframe);
         effort 20 N m (estimate: 30x the 0.64 N m gravity torque, servo-class actuator);
         velocity 3 rad/s (estimate: about 7x the 0.45 rad/s swing peak) -->
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="20.0" velocity="3.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <!-- CoM 0.065 m below joint 1 along -z: DESIGN.md §5 -->
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <!-- 1.0 kg: DESIGN.md §5 -->
      <mass value="1.0"/>
      <!-- kg m^2 about the CoM: ixx (joint axis) = 1.41e-3 DESIGN.md §5; iyy = ixx
           (estimate: axisymmetric rod); izz = 5e-5 (estimate: 1/2 m r^2, r = 0.01 m);
           zero products (estimate: symmetric rod) -->
      <inertia ixx="1.41e-3" ixy="0" ixz="0" iyy="1.41e-3" iyz="0" izz="5e-5"/>
    </inertial>
    <!-- Visual only: rod radius 0.01 m (estimate), length 0.13 m (DESIGN.md §5),
         centred at its midpoint -->
    <visual name="rod">
      <origin xyz="0 0 -0.065" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.01" length="0.13"/>
      </geometry>
      <material name="aluminium">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link1"/>
    <child link="tip"/>
    <!-- rod end: 0.13 m along -z, DESIGN.md §5 -->
    <origin xyz="0 0 -0.13" rpy="0 0 0"/>
  </joint>

  <!-- No <inertial>: massless frame at the rod's free end -->
  <link name="tip"/>
</robot>
