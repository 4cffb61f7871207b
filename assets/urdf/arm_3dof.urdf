<?xml version="1.0" encoding="utf-8"?>
<!--
  arm_3dof.urdf: the paper's 3-DOF planar arm (section V), pick-and-place.

  Frames (DESIGN.md §3): planar arm in the body y-z plane, every joint axis body +x.
    arm_mount    root link. The simulator fixes it to the UAV body with its origin
                 d = 0.12 m below the UAV CoM along body -z (DESIGN.md §5, set by the
                 scenario/mount, not by this file), axes parallel to B. Its origin is
                 joint 1's location. It carries the base servo (0.25 kg), which moves
                 with the UAV and not with the arm.
    jointN       revolute, axis +x. Each angle is relative to the previous link, measured
                 from that link's -z axis, positive toward +y: rotating (0,0,-1) about +x
                 by q gives (0, sin q, -cos q). At q = 0 all links hang along -z.
    linkN        frame at joint N, link along its own -z axis.
    gripper_tip  massless frame at the end of link3; the payload attaches here.

  Parameters, DESIGN.md §5 (estimated from DJI S1000-class hardware; the paper gives none):
    link lengths              0.22, 0.18, 0.12 m (0.52 m extended; link3 includes gripper)
    base servo                0.25 kg fixed at joint 1
    moving masses             0.34, 0.27, 0.455 kg (total 1.065 kg, 1.315 kg with servo)
    CoM from proximal joint   0.1812, 0.1467, 0.0847 m along the link (-z)
    ixx about own CoM         1.469e-3, 8.15e-4, 3.80e-4 kg m^2 (joint axis)

  Inertia components the planar motion does not see (estimates, chosen here):
    base servo   box 0.04 (x) x 0.03 (y) x 0.05 (z) m, 0.25 kg, I = m/12 (b^2 + c^2):
                 ixx = 7.08e-5, iyy = 8.54e-5, izz = 5.21e-5 kg m^2
    linkN iyy    = ixx (slender link, about axisymmetric about its long axis, so the two
                 transverse moments are equal)
    linkN izz    1/2 m r^2 about the long axis: link1 r = 0.02 m -> 6.8e-5, link2
                 r = 0.02 m -> 5.4e-5, link3 (wider gripper) r = 0.03 m -> 2.05e-4 kg m^2
    products     all zero (estimate: links symmetric about their own y-z and x-z planes)
  Triangle inequality for every body: with iyy = ixx, ixx + iyy >= izz holds since
  izz < 2 ixx, and ixx + izz >= iyy trivially; servo 7.08e-5 + 5.21e-5 >= 8.54e-5 etc.

  Numerical check (python3, planar FK, y = sum L_i sin(theta_i), z = -sum L_i cos(theta_i),
  theta_i = q1 + ... + qi; positions relative to joint 1, in the mount frame):
    reach  (16.40, -36.58, 20.18) deg = (0.286234, -0.638441, 0.352207) rad
      joint2 (y, z) = (0.0621, -0.2110) m, joint3 = (0.0000, -0.3800) m
      gripper_tip   = (2.0e-5, -0.500000) m: 0.50 m below joint 1, y = 0 to 2e-5 m
      gripper absolute angle q1 + q2 + q3 = 0.00 deg (vertical, pointing down)
    stowed (90, -160, 140) deg = (1.570796, -2.792527, 2.443461) rad
      link1 horizontal toward +y: joint2 = (0.2200, 0.0000) m
      link2 folds back under it: joint3 = (0.0509, -0.0616) m
      gripper_tip   = (0.1636, -0.1026) m, gripper absolute angle 70 deg
      the 0.52 m arm folds into a 0.22 x 0.10 m envelope just below the mount.
  Both configurations lie inside the joint limits below.
  Gravity torque, arm horizontal, no payload: joint1 3.74 N m, joint2 1.57 N m,
  joint3 0.38 N m (g = 9.81 m/s^2), below the efforts 6, 4, 2 N m.
  Triangular 5 s stowed-to-reach profiles peak at 0.51, 0.86, 0.84 rad/s, below 3 rad/s.
-->
<robot name="arm_3dof">
  <link name="arm_mount">
    <inertial>
      <!-- base servo at joint 1: DESIGN.md §5 -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <!-- 0.25 kg: DESIGN.md §5 -->
      <mass value="0.25"/>
      <!-- kg m^2, estimate: solid box 0.04 x 0.03 x 0.05 m (x, y, z) of 0.25 kg -->
      <inertia ixx="7.08e-5" ixy="0" ixz="0" iyy="8.54e-5" iyz="0" izz="5.21e-5"/>
    </inertial>
    <!-- Visual only: the servo block, 0.04 x 0.03 x 0.05 m (estimate) -->
    <visual name="base_servo">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.04 0.03 0.05"/>
      </geometry>
      <material name="servo">
        <color rgba="0.1 0.1 0.1 1.0"/>
      </material>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="arm_mount"/>
    <child link="link1"/>
    <!-- at the arm_mount origin (joint 1 location) -->
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <!-- body +x: DESIGN.md §3 -->
    <axis xyz="1 0 0"/>
    <!-- -100 .. +100 deg = -1.745329 .. +1.745329 rad (estimate: covers stowed 90 deg and
         reach 16.40 deg); effort 6 N m (estimate: 1.6x the 3.74 N m horizontal gravity
         torque, leaves room for a payload); velocity 3 rad/s (estimate) -->
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" effort="6.0" velocity="3.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <!-- CoM 0.1812 m from joint 1 along -z: DESIGN.md §5 -->
      <origin xyz="0 0 -0.1812" rpy="0 0 0"/>
      <!-- 0.34 kg: DESIGN.md §5 -->
      <mass value="0.34"/>
      <!-- kg m^2 about own CoM: ixx 1.469e-3 DESIGN.md §5; iyy = ixx (estimate);
           izz 6.8e-5 = 1/2 m r^2, r = 0.02 m (estimate) -->
      <inertia ixx="1.469e-3" ixy="0" ixz="0" iyy="1.469e-3" iyz="0" izz="6.8e-5"/>
    </inertial>
    <!-- Visual only: tube radius 0.015 m (estimate), length 0.22 m (DESIGN.md §5) -->
    <visual name="link1_tube">
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.015" length="0.22"/>
      </geometry>
      <material name="aluminium">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <!-- end of link1: 0.22 m along -z, DESIGN.md §5 -->
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <!-- -170 .. +170 deg = -2.967060 .. +2.967060 rad (estimate: covers stowed -160 deg
         and reach -36.58 deg); effort 4 N m (estimate: 2.5x the 1.57 N m gravity torque);
         velocity 3 rad/s (estimate) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="4.0" velocity="3.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <!-- CoM 0.1467 m from joint 2 along -z: DESIGN.md §5 -->
      <origin xyz="0 0 -0.1467" rpy="0 0 0"/>
      <!-- 0.27 kg: DESIGN.md §5 -->
      <mass value="0.27"/>
      <!-- kg m^2 about own CoM: ixx 8.15e-4 DESIGN.md §5; iyy = ixx (estimate);
           izz 5.4e-5 = 1/2 m r^2, r = 0.02 m (estimate) -->
      <inertia ixx="8.15e-4" ixy="0" ixz="0" iyy="8.15e-4" iyz="0" izz="5.4e-5"/>
    </inertial>
    <!-- Visual only: tube radius 0.012 m (estimate), length 0.18 m (DESIGN.md §5) -->
    <visual name="link2_tube">
      <origin xyz="0 0 -0.09" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.18"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <!-- end of link2: 0.18 m along -z, DESIGN.md §5 -->
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <!-- -170 .. +170 deg = -2.967060 .. +2.967060 rad (estimate: covers stowed 140 deg
         and reach 20.18 deg); effort 2 N m (estimate: 5x the 0.38 N m gravity torque);
         velocity 3 rad/s (estimate) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="2.0" velocity="3.0"/>
  </joint>

  <link name="link3">
    <inertial>
      <!-- CoM 0.0847 m from joint 3 along -z: DESIGN.md §5 (includes wrist servo and gripper) -->
      <origin xyz="0 0 -0.0847" rpy="0 0 0"/>
      <!-- 0.455 kg: DESIGN.md §5 -->
      <mass value="0.455"/>
      <!-- kg m^2 about own CoM: ixx 3.80e-4 DESIGN.md §5; iyy = ixx (estimate);
           izz 2.05e-4 = 1/2 m r^2, r = 0.03 m (estimate: gripper wider than a tube) -->
      <inertia ixx="3.80e-4" ixy="0" ixz="0" iyy="3.80e-4" iyz="0" izz="2.05e-4"/>
    </inertial>
    <!-- Visual only: wrist tube, radius 0.012 m (estimate), 0.07 m long -->
    <visual name="link3_tube">
      <origin xyz="0 0 -0.035" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.012" length="0.07"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <!-- Visual only: gripper block 0.03 x 0.06 x 0.05 m, last 0.05 m of the 0.12 m link
         (estimate) -->
    <visual name="gripper">
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.06 0.05"/>
      </geometry>
      <material name="servo"/>
    </visual>
  </link>

  <joint name="gripper_joint" type="fixed">
    <parent link="link3"/>
    <child link="gripper_tip"/>
    <!-- end of link3: 0.12 m along -z, DESIGN.md §5 -->
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>

  <!-- No <inertial>: massless frame; the optional payload attaches here -->
  <link name="gripper_tip"/>
</robot>
