<!-- The helicopter of Jaulin, "Mobile robotics: Inertial" (2024), ex. 25 "Helicopter looping",
     course parameters. MuJoCo frames (z up). The book's frames have z down: see models/frames.py
     for the map and models/helicopter.py (HelicopterParams) for the one source of every number
     written here. -->
<mujoco model="helicopter">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4 at the book's dt = 0.01 s: the flight is smooth (no contact until a crash ends the
       episode) and the wrench is linear in the held ctrl, so MuJoCo's RK4 (4th order for free
       bodies since MuJoCo 4.0) follows ex. 25's equations (4.2) to 3e-10 relative over 10 s of
       tumbling flight, 1.4e-7 m; Euler and implicitfast, first order, are 0.4-0.5 m off in the
       same run (scripts/agreement.py, vehicle helicopter). -->
  <!-- Contacts off: an episode ends at the first touch of the floor, so contact forces never
       act in flight; the crash test is the closed-form clearance of models/floor.py
       (with contacts on, every RK4 stage runs the collision and constraint stages). -->
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <!-- The shared scene (sky, floor, sun, render settings); class "scene" below sizes it. -->
  <include file="scene.xml"/>

  <visual>
    <!-- shadowclip keeps the shadow map tight around the vehicle (rotor radius 1.8 m). -->
    <map shadowclip="5"/>
  </visual>

  <asset>
    <material name="hull" rgba="0.85 0.2 0.12 1"/>
    <material name="canopy" rgba="0.15 0.25 0.4 0.9"/>
    <material name="metal" rgba="0.3 0.3 0.32 1"/>
    <material name="blade" rgba="0.12 0.12 0.12 1"/>
    <material name="disk" rgba="0.7 0.7 0.75 0.25"/>
    <material name="tail_blade" rgba="0.95 0.85 0.1 1"/>
    <material name="target" rgba="1 0.6 0.1 0.35"/>
  </asset>

  <default>
    <!-- The scene's figures (models/scene.xml): floor half-sides, checker tiling, sun (the
         floor and the sun's height fit the loops of ex. 25). -->
    <default class="scene">
      <geom size="200 200 0.1"/>
      <material texrepeat="100 100"/>
      <light pos="0 0 40"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
    <default class="collision">
      <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0"/>
    </default>
    <default class="actuator_site">
      <site group="5" size="0.05" rgba="1 1 0 1"/>
    </default>
  </default>

  <worldbody>
    <!-- The target pose; the env moves this mocap body. Visual only: a sphere and its nose. -->
    <body name="target" mocap="true" pos="0 0 10">
      <geom class="visual" type="sphere" size="0.3" material="target"/>
      <geom class="visual" type="capsule" fromto="0 0 0 1.2 0 0" size="0.04" rgba="1 0.6 0.1 0.8"/>
    </body>

    <body name="vehicle" pos="0 0 10">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="10" diaginertia="10 20 20"/>
      <!-- Follows the centre of mass from 8 m off the right of the book scenario's loop (heading
           0.4 rad, book frame), 20 deg towards its front and 15 deg above: the loop is seen from
           the side, the whole rotor disk stays in the frame. -->
      <camera name="track" mode="trackcom" pos="-0.4 -7.68 2.08" xyaxes="9.6 -0.5 0 1.3 24.96 92.41"/>
      <site name="imu" pos="0 0 0" size="0.02" group="5"/>

      <geom name="fuselage" class="collision" type="box" size="0.8 0.4 0.45" pos="0.1 0 0"/>
      <geom name="rotor_disk" class="collision" type="cylinder" size="1.8 0.03" pos="0 0 0.62"/>
      <geom name="tail_boom" class="collision" type="capsule" fromto="-0.6 0 0.1 -2.1 0 0.25"
            size="0.1"/>
      <geom name="skids" class="collision" type="box" size="0.6 0.4 0.04" pos="0.05 0 -0.62"/>

      <geom class="visual" type="ellipsoid" size="0.75 0.38 0.42" pos="0.1 0 0" material="hull"/>
      <geom class="visual" type="ellipsoid" size="0.4 0.3 0.26" pos="0.45 0 0.12"
            material="canopy"/>
      <geom class="visual" type="capsule" fromto="-0.5 0 0.1 -2.0 0 0.25" size="0.07"
            material="hull"/>
      <geom class="visual" type="box" size="0.16 0.025 0.28" pos="-2.0 0 0.42" material="hull"/>
      <geom class="visual" type="box" size="0.1 0.32 0.015" pos="-1.6 0 0.2" material="metal"/>
      <geom class="visual" type="cylinder" fromto="0 0 0.4 0 0 0.62" size="0.04" material="metal"/>
      <geom class="visual" type="cylinder" size="1.8 0.008" pos="0 0 0.62" material="disk"/>
      <geom class="visual" type="box" size="1.8 0.08 0.012" pos="0 0 0.63" material="blade"/>
      <geom class="visual" type="box" size="0.08 1.8 0.012" pos="0 0 0.63" material="blade"/>
      <geom class="visual" type="cylinder" size="0.36 0.008" pos="-2.0 0.1 0.3" zaxis="0 1 0"
            material="disk"/>
      <geom class="visual" type="box" size="0.36 0.012 0.04" pos="-2.0 0.11 0.3"
            material="tail_blade"/>
      <geom class="visual" type="box" size="0.04 0.012 0.36" pos="-2.0 0.11 0.3"
            material="tail_blade"/>
      <geom class="visual" type="capsule" fromto="-0.55 0.38 -0.62 0.65 0.38 -0.62" size="0.03"
            material="metal"/>
      <geom class="visual" type="capsule" fromto="-0.55 -0.38 -0.62 0.65 -0.38 -0.62" size="0.03"
            material="metal"/>
      <geom class="visual" type="capsule" fromto="0.35 0.2 -0.3 0.35 0.38 -0.62" size="0.025"
            material="metal"/>
      <geom class="visual" type="capsule" fromto="0.35 -0.2 -0.3 0.35 -0.38 -0.62" size="0.025"
            material="metal"/>
      <geom class="visual" type="capsule" fromto="-0.3 0.2 -0.3 -0.3 0.38 -0.62" size="0.025"
            material="metal"/>
      <geom class="visual" type="capsule" fromto="-0.3 -0.2 -0.3 -0.3 -0.38 -0.62" size="0.025"
            material="metal"/>

      <!-- Sites aligned with the body. The main rotor's lies on the body's z axis: its thrust
           passes through the centre of mass, as in ex. 25. The tail rotor's is at the book's
           (-l, 0, 0); its gear is a pure torque, so the site's position does not matter. -->
      <site name="main_rotor" class="actuator_site" pos="0 0 0.62"/>
      <site name="tail_rotor" class="actuator_site" pos="-2 0 0"/>
    </body>
  </worldbody>

  <!-- ctrl = u_i of ex. 25; gear = column i of the input matrix M mapped by T = diag(1, -1, -1)
       (book z down -> MuJoCo z up): u1 thrust beta1 w1^2 = 200 N along +z and the main rotor's
       drag, -delta1 w1^2 = -40 N m about the book's z, i.e. +40 N m about MuJoCo's z; u2 roll
       beta2 w1^2 = 20 N m about x; u3 pitch beta3 w1^2 = 20 N m about the book's y = MuJoCo's -y;
       u4 tail rotor -beta4 l w2^2 = -40 N m about the book's z, +40 N m about MuJoCo's z.
       The book's model gives the tail rotor no side force: it is a pure torque here. -->
  <actuator>
    <motor name="collective" site="main_rotor" gear="0 0 200 0 0 40" ctrlrange="0 2"/>
    <motor name="roll_cyclic" site="main_rotor" gear="0 0 0 20 0 0" ctrlrange="-5 5"/>
    <motor name="pitch_cyclic" site="main_rotor" gear="0 0 0 0 -20 0" ctrlrange="-5 5"/>
    <motor name="tail_rotor" site="tail_rotor" gear="0 0 0 0 0 40" ctrlrange="-3 1"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>

  <!-- Exact hover: u1 = m g / (beta1 w1^2) = 98.1 / 200 = 0.4905 carries the weight and
       u4 = -delta1 w1^2 u1 / (beta4 l w2^2) = -0.4905 cancels the main rotor's drag. -->
  <keyframe>
    <key name="hover" qpos="0 0 10 1 0 0 0" ctrl="0.4905 0 0 -0.4905"/>
  </keyframe>
</mujoco>
