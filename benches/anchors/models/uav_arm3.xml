<!-- Timing model for benches/anchors, equivalent to uav_arm3.urdf: free UAV body + planar
     3-DOF arm (hinges about +x), joint 1 0.12 m below the UAV CoM. The arm_mount body
     (0.25 kg base servo, no joint) is fused into base_link by fusestatic, as Pinocchio
     merges a fixed joint's child into its parent. No joint limits, no damping or
     armature, no geoms, contacts disabled, gravity on, RK4, dt = 1 ms. -->
<mujoco model="uav_arm3">
  <compiler angle="radian" fusestatic="true" inertiafromgeom="false" autolimits="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base_link" pos="0 0 10">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="9.0" diaginertia="0.40 0.37 0.65"/>
      <body name="arm_mount" pos="0 0 -0.12">
        <inertial pos="0 0 0" mass="0.25" diaginertia="7.08e-5 8.54e-5 5.21e-5"/>
        <body name="link1" pos="0 0 0">
          <joint name="joint1" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0 -0.1812" mass="0.34" diaginertia="1.469e-3 1.469e-3 6.8e-5"/>
          <body name="link2" pos="0 0 -0.22">
            <joint name="joint2" type="hinge" axis="1 0 0"/>
            <inertial pos="0 0 -0.1467" mass="0.27" diaginertia="8.15e-4 8.15e-4 5.4e-5"/>
            <body name="link3" pos="0 0 -0.18">
              <joint name="joint3" type="hinge" axis="1 0 0"/>
              <inertial pos="0 0 -0.0847" mass="0.455" diaginertia="3.80e-4 3.80e-4 2.05e-4"/>
              <site name="gripper_tip" pos="0 0 -0.12"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
