<!-- Timing model for benches/anchors, equivalent to uav.urdf: one free body, 9 kg,
     inertia diag(0.40, 0.37, 0.65) about its CoM at the body origin. No geoms, contacts
     disabled, gravity on, RK4, dt = 1 ms. -->
<mujoco model="uav">
  <compiler angle="radian" fusestatic="true" inertiafromgeom="false" autolimits="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base_link" pos="0 0 10">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="9.0" diaginertia="0.40 0.37 0.65"/>
    </body>
  </worldbody>
</mujoco>
