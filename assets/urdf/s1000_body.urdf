<?xml version="1.0" encoding="utf-8"?>
<!--
  s1000_body.urdf: rigid body of the DJI S1000 octocopter (no rotors, no arm).

  Frame base_link = body frame B (DESIGN.md §3): origin at the UAV centre of mass,
  x forward, y left, z up (along the thrust).

  Mass and inertia: DESIGN.md §5, estimated from DJI S1000 specifications (diagonal
  wheelbase 1045 mm, takeoff weight 6 to 11 kg); the paper gives none.
    mass                 9.0 kg  (frame, two 6S packs, avionics, mount)
    ixx, iyy, izz        0.40, 0.37, 0.65 kg m^2 about the CoM, in B
    ixy, ixz, iyz        0 kg m^2 (estimate: frame symmetric about its x-z and y-z planes)
  Triangle inequality: 0.40 + 0.37 = 0.77 >= 0.65, 0.40 + 0.65 >= 0.37, 0.37 + 0.65 >= 0.40.

  Rotors (positions, spin, k_f, k_m, inertia) are NOT described here: they belong to the
  vehicle file in assets/vehicles/. The visual geometry below is for display only and
  carries no physics.
-->
<robot name="s1000">
  <link name="base_link">
    <inertial>
      <!-- CoM at the link origin (DESIGN.md §3: B has its origin at the CoM) -->
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <!-- 9.0 kg: DESIGN.md §5 -->
      <mass value="9.0"/>
      <!-- kg m^2 about the CoM: DESIGN.md §5; zero products: estimate (symmetric frame) -->
      <inertia ixx="0.40" ixy="0" ixz="0" iyy="0.37" iyz="0" izz="0.65"/>
    </inertial>

    <!-- Visuals (display only). Frame plane 0.05 m above the CoM: estimate, because the
         two battery packs and the arm mount hang below the centre plate. -->
    <!-- Centre plate: radius 0.15 m, thickness 0.04 m (estimate from S1000 photos) -->
    <visual name="centre_plate">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.15" length="0.04"/>
      </geometry>
      <material name="carbon">
        <color rgba="0.15 0.15 0.15 1.0"/>
      </material>
    </visual>
    <!-- Arms: four bars 1.045 m long (diagonal wheelbase, DESIGN.md §5), each joining two
         opposite rotors at azimuths 22.5 deg + k 45 deg (DESIGN.md §5), so yaw 22.5, 67.5,
         112.5, 157.5 deg = 0.3927, 1.1781, 1.9635, 2.7489 rad. Section 0.03 x 0.03 m:
         estimate (carbon tube about 25 mm plus folding hinge). -->
    <visual name="arms_k0_k4">
      <origin xyz="0 0 0.05" rpy="0 0 0.39269908"/>
      <geometry>
        <box size="1.045 0.03 0.03"/>
      </geometry>
      <material name="carbon"/>
    </visual>
    <visual name="arms_k1_k5">
      <origin xyz="0 0 0.05" rpy="0 0 1.17809725"/>
      <geometry>
        <box size="1.045 0.03 0.03"/>
      </geometry>
      <material name="carbon"/>
    </visual>
    <visual name="arms_k2_k6">
      <origin xyz="0 0 0.05" rpy="0 0 1.96349541"/>
      <geometry>
        <box size="1.045 0.03 0.03"/>
      </geometry>
      <material name="carbon"/>
    </visual>
    <visual name="arms_k3_k7">
      <origin xyz="0 0 0.05" rpy="0 0 2.74889357"/>
      <geometry>
        <box size="1.045 0.03 0.03"/>
      </geometry>
      <material name="carbon"/>
    </visual>
    <!-- Battery packs below the plate: 0.20 x 0.15 x 0.08 m block centred 0.04 m below
         the CoM (estimate, two 6S packs side by side) -->
    <visual name="batteries">
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry>
        <box size="0.20 0.15 0.08"/>
      </geometry>
      <material name="battery">
        <color rgba="0.8 0.7 0.1 1.0"/>
      </material>
    </visual>
  </link>
</robot>
