<!-- The rolling disk of Jaulin, "Mobile robotics: Inertial" (2024), ex. 20: m = 5 kg, r = 1 m.
     MuJoCo frames (z up) are the frames of ex. 20 itself: world z up, body x along the axle, the
     disk in the body y-z plane, so that R = R_euler(phi, theta, psi) of (2.1) with phi the spin,
     theta the stand angle and psi the heading. models/rolling_disk.py (RollingDiskParams) is the
     one source of every number written here; build_model writes them in. -->
<mujoco model="rolling_disk">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4 at 1 ms: against (20.5) over 20.6's 10 s, implicitfast (first order) drifts 0.45 m,
       RK4 5 mm, and halving the step changes RK4's result by < 1e-4 m. The elliptic cone with a
       stiff contact (see the collision class) keeps the contact point's creep at ~2e-4 m/s;
       noslip iterations and impratio were tried and changed nothing measurable. -->
  <option timestep="0.001" integrator="RK4" cone="elliptic" gravity="0 0 -9.81"/>

  <!-- The shared scene (sky, floor, sun, render settings); class "scene" below sizes it. -->
  <include file="scene.xml"/>

  <visual>
    <map shadowclip="4"/>
  </visual>

  <asset>
    <material name="disk" rgba="0.2 0.45 0.85 1"/>
    <material name="rim" rgba="0.1 0.1 0.12 1"/>
    <material name="mark" rgba="0.95 0.8 0.1 1"/>
    <material name="axle" rgba="0.85 0.15 0.15 1"/>
    <material name="target" rgba="1 0.6 0.1 0.35"/>
  </asset>

  <default>
    <!-- The scene's figures (models/scene.xml): floor half-sides and the contact surface
         the disk rolls on (the same as the rim's, see the collision class), checker
         tiling, sun. -->
    <default class="scene">
      <geom size="80 80 0.1" condim="3" friction="1.5 0 0" solref="0.002 1"
            solimp="0.99 0.999 0.001"/>
      <material texrepeat="60 60"/>
      <light pos="0 0 30"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
    <!-- The contact surface: see rolling_disk.py (RollingDiskParams) for the choice of values. -->
    <default class="collision">
      <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0" condim="3" friction="1.5 0 0"
            solref="0.002 1" solimp="0.99 0.999 0.001"/>
    </default>
  </default>

  <worldbody>
    <!-- World-fixed frame of the steer torque (about the world's vertical). -->
    <site name="world" pos="0 0 0" size="0.01" group="5"/>

    <!-- The target pose; the env moves this mocap body. Visual only. -->
    <body name="target" mocap="true" pos="0 0 1">
      <geom class="visual" type="cylinder" size="1 0.005" zaxis="1 0 0" material="target"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.6 0 0" size="0.03" rgba="1 0.6 0.1 0.8"/>
    </body>

    <body name="vehicle" pos="0 0 1">
      <freejoint name="root"/>
      <!-- Thin uniform disk: I = m r^2 (1/2, 1/4, 1/4) about (axle, in-plane, in-plane). -->
      <inertial pos="0 0 0" mass="5" diaginertia="2.5 1.25 1.25"/>
      <camera name="track" mode="trackcom" pos="-4.5 -4.5 2.6" xyaxes="1 -1 0 2.6 2.6 9"/>
      <site name="imu" pos="0 0 0" size="0.02" group="5"/>

      <geom name="rim" class="collision" type="cylinder" size="1 0.00001" zaxis="1 0 0"/>
      <geom class="visual" type="cylinder" size="0.97 0.02" zaxis="1 0 0" material="disk"/>
      <geom class="visual" type="cylinder" size="1 0.012" zaxis="1 0 0" material="rim"/>
      <!-- Spokes and a dot: the spin is visible. -->
      <geom class="visual" type="box" size="0.025 0.9 0.04" material="mark"/>
      <geom class="visual" type="box" size="0.025 0.04 0.9" material="mark"/>
      <geom class="visual" type="sphere" size="0.12" pos="0 0.6 0.6" material="axle"/>
      <geom class="visual" type="capsule" fromto="-0.15 0 0 0.15 0 0" size="0.06" material="axle"/>
    </body>
  </worldbody>

  <!-- drive: torque (N m) about the axle (body x); steer: torque (N m) about the world's
       vertical (gear in the frame of the world site). -->
  <actuator>
    <motor name="drive" site="imu" gear="0 0 0 1 0 0" ctrlrange="-10 10"/>
    <motor name="steer" site="imu" refsite="world" gear="0 0 0 0 0 1" ctrlrange="-20 20"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
