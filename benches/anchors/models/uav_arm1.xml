<!-- Timing model for benches/anchors, equivalent to uav_arm1.urdf: free UAV body + 1-DOF
     arm, hinge about body +x 0.12 m below the UAV CoM. No joint limits, no damping or
     armature, no geoms, contacts disabled, gravity on, RK4, dt = 1 ms. -->
<mujoco model="uav_arm1">
  <compiler angle="radian" fusestatic="true" inertiafromgeom="false" autolimits="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base_link" pos="0 0 10">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="9.0" diaginertia="0.40 0.37 0.65"/>
      <body name="link1" pos="0 0 -0.12">
        <joint name="joint1" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0 -0.065" mass="1.0" diaginertia="1.41e-3 1.41e-3 5e-5"/>
        <site name="tip" pos="0 0 -0.13"/>
      </body>
    </body>
  </worldbody>
</mujoco>
