<!-- The quadrotor of Jaulin, "Mobile robotics: Inertial" (2024), §4.3, course parameters.
     MuJoCo frames (z up). The book's frames have z down: see models/frames.py for the map and
     models/quadrotor.py (QuadrotorParams) for the one source of every number written here. -->
<mujoco model="quadrotor">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4: the dynamics are smooth (no contact in flight), so MuJoCo's RK4 (4th order for free
       bodies since MuJoCo 4.0) follows the book's equations (4.2) to ~5e-10 relative at the book's
       dt = 0.01 s over 10 s of tumbling flight; scripts/agreement.py prints the table. -->
  <!-- Contacts off: an episode ends at the first touch of the floor, so contact forces never
       act in flight; the crash test is the closed-form clearance of models/floor.py
       (with contacts on, every RK4 stage runs the collision and constraint stages). -->
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <!-- The shared scene (sky, floor, sun, render settings); class "scene" below sizes it. -->
  <include file="scene.xml"/>

  <visual>
    <!-- shadowclip keeps the shadow map tight around the vehicle (no acne on the floor). -->
    <map shadowclip="3"/>
  </visual>

  <asset>
    <material name="hull" rgba="0.85 0.85 0.88 1"/>
    <material name="arm" rgba="0.3 0.3 0.32 1"/>
    <material name="front" rgba="0.15 0.35 0.9 0.8"/>
    <material name="rear" rgba="0.08 0.08 0.08 0.8"/>
    <material name="right" rgba="0.85 0.15 0.15 0.8"/>
    <material name="left" rgba="0.15 0.7 0.2 0.8"/>
    <material name="target" rgba="1 0.6 0.1 0.35"/>
  </asset>

  <default>
    <!-- The scene's figures (models/scene.xml): floor half-sides, checker tiling, sun. -->
    <default class="scene">
      <geom size="60 60 0.1"/>
      <material texrepeat="50 50"/>
      <light pos="0 0 30"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
    <default class="collision">
      <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0"/>
    </default>
    <default class="rotor_site">
      <site group="5" type="cylinder" size="0.05 0.01" rgba="1 1 0 1"/>
    </default>
  </default>

  <worldbody>
    <!-- The target pose; the env moves this mocap body. Visual only. -->
    <body name="target" mocap="true" pos="0 0 2">
      <geom class="visual" type="sphere" size="0.25" material="target"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.8 0 0" size="0.03" rgba="1 0.6 0.1 0.8"/>
    </body>

    <body name="vehicle" pos="0 0 2">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="10" diaginertia="10 10 20"/>
      <camera name="track" mode="trackcom" pos="-4 -4 2.4" xyaxes="1 -1 0 2.4 2.4 8"/>
      <site name="imu" pos="0 0 0" size="0.02" group="5"/>

      <geom name="hull" class="collision" type="box" size="0.3 0.3 0.1"/>
      <geom class="visual" type="box" size="0.28 0.28 0.09" material="hull"/>
      <geom class="visual" type="box" size="0.12 0.06 0.04" pos="0.3 0 0.02" material="front"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 -1 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 -1 0 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 1 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 1 0 0" size="0.04" material="arm"/>
      <!-- Rotor i of the book at T q_i: right (0,-l,0), rear (-l,0,0), left (0,l,0), front (l,0,0). -->
      <geom class="visual" type="cylinder" size="0.42 0.015" pos="0 -1 0.08" material="right"/>
      <geom class="visual" type="cylinder" size="0.42 0.015" pos="-1 0 0.08" material="rear"/>
      <geom class="visual" type="cylinder" size="0.42 0.015" pos="0 1 0.08" material="left"/>
      <geom class="visual" type="cylinder" size="0.42 0.015" pos="1 0 0.08" material="front"/>
      <geom class="collision" type="cylinder" size="0.45 0.05" pos="0 -1 0.05"/>
      <geom class="collision" type="cylinder" size="0.45 0.05" pos="-1 0 0.05"/>
      <geom class="collision" type="cylinder" size="0.45 0.05" pos="0 1 0.05"/>
      <geom class="collision" type="cylinder" size="0.45 0.05" pos="1 0 0.05"/>
      <site name="rotor1" class="rotor_site" pos="0 -1 0"/>
      <site name="rotor2" class="rotor_site" pos="-1 0 0"/>
      <site name="rotor3" class="rotor_site" pos="0 1 0"/>
      <site name="rotor4" class="rotor_site" pos="1 0 0"/>
    </body>
  </worldbody>

  <!-- ctrl = omega_i |omega_i| (rad^2/s^2): thrust beta*ctrl along the site's z, yaw reaction
       -s_i*delta*ctrl about it (s = -1, 1, -1, 1 in the book's z-down body frame). -->
  <actuator>
    <motor name="rotor1" site="rotor1" gear="0 0 2 0 0 1" ctrlrange="0 49"/>
    <motor name="rotor2" site="rotor2" gear="0 0 2 0 0 -1" ctrlrange="0 49"/>
    <motor name="rotor3" site="rotor3" gear="0 0 2 0 0 1" ctrlrange="0 49"/>
    <motor name="rotor4" site="rotor4" gear="0 0 2 0 0 -1" ctrlrange="0 49"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>

  <!-- Exact hover: each rotor carries m g / 4, i.e. ctrl = m g / (4 beta) = 12.2625. -->
  <keyframe>
    <key name="hover" qpos="0 0 2 1 0 0 0" ctrl="12.2625 12.2625 12.2625 12.2625"/>
  </keyframe>
</mujoco>
