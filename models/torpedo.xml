<!-- The torpedo AUV "Riptide" of Jaulin, "Mobile robotics: Inertial" (2024), ex. 23.
     MuJoCo frames (z up; the book's z points down, depth = -z here): see models/frames.py for the
     map and models/torpedo.py (TorpedoParams) for the one source of every number written here.
     The hydrodynamic forces that depend on the state (fin lift ~ v|v|, hull drag and damping)
     are not MuJoCo's fluid model: torpedo.step_mujoco refreshes the fins' ctrl and writes the
     hull's force to xfrc_applied before every mj_step (see models/README.md for why). -->
<mujoco model="torpedo">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4 at the book's dt: the rigid body (gyroscopic terms, rotation) is integrated at 4th
       order; the state-dependent hydrodynamic forces are held over each step (1st order). The
       fastest time constants (sway 0.0125 s, roll 0.044 s) stay inside the explicit stability
       limit 2*dt; against (4.2) the error is 0.3 % of the distance run (tests/test_torpedo.py).
       RK4 beat Euler and implicitfast by ~10-40 % there (no contacts in the water). -->
  <!-- Contacts off: an episode ends at the first touch of the floor, so contact forces never
       act in flight; the crash test is the closed-form clearance of models/floor.py
       (with contacts on, every RK4 stage runs the collision and constraint stages). -->
  <option timestep="0.01" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <!-- Its own world under water, not models/scene.xml: a sea sky, the sand `seabed` 16 m
       deep, the water surface and a sun that follows the vehicle. -->
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048" offsamples="2"/>
    <map shadowclip="2" znear="0.05" zfar="60"/>
    <headlight ambient="0.35 0.35 0.38" diffuse="0.45 0.45 0.45"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.35 0.6 0.75" rgb2="0.02 0.1 0.2"
             width="512" height="512"/>
    <texture name="sand" type="2d" builtin="checker" rgb1="0.55 0.5 0.38" rgb2="0.6 0.56 0.44"
             width="512" height="512" mark="edge" markrgb="0.45 0.42 0.32"/>
    <material name="seabed" texture="sand" texrepeat="40 40"/>
    <material name="surface" rgba="0.55 0.75 0.9 0.2"/>
    <material name="hull" rgba="0.95 0.5 0.1 1"/>
    <material name="fin" rgba="0.15 0.15 0.18 1"/>
    <material name="propeller" rgba="0.6 0.6 0.62 1"/>
    <material name="target" rgba="0.2 0.9 0.3 0.4"/>
  </asset>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
    <default class="collision">
      <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0"/>
    </default>
    <default class="fin_site">
      <site group="5" type="sphere" size="0.1" rgba="1 1 0 1"/>
    </default>
  </default>

  <worldbody>
    <!-- Seabed 16 m deep: the only thing the torpedo can touch, named `floor` for the crash test
         (mjcf.vehicle_spec adds the `contacts` sensor on it); from Torpedo-v2 on, touching it
         ends an episode. -->
    <geom name="floor" type="plane" pos="0 0 -16" size="200 200 0.1" material="seabed"/>
    <!-- Water surface, depth 0: visual only (a plane collides with everything below it). -->
    <geom name="surface" class="visual" type="plane" size="200 200 0.1" material="surface"/>

    <body name="vehicle" pos="0 0 -5" gravcomp="1">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="62831.85307179586"
                diaginertia="31415.92653589793 539306.7388662478 539306.7388662478"/>
      <camera name="track" mode="trackcom" pos="-15 -15 2.5" xyaxes="1 -1 0 1 1 4.3"/>
      <site name="imu" pos="0 0 0" size="0.05" group="5"/>
      <!-- Sunlight from straight above, kept 2.5 m over the vehicle (under the surface, so that the
           surface plane casts no shadow): its shadow on the seabed marks where it is. -->
      <light name="sun" mode="trackcom" directional="true" pos="0 0 2.5" dir="0 0 -1"
             castshadow="true" diffuse="0.6 0.6 0.6"/>

      <geom name="hull" class="collision" type="cylinder" fromto="-5 0 0 5 0 0" size="1"/>
      <geom class="visual" type="cylinder" fromto="-4.6 0 0 4.2 0 0" size="1" material="hull"/>
      <geom class="visual" type="ellipsoid" pos="4.2 0 0" size="0.8 1 1" material="hull"/>
      <geom class="visual" type="cylinder" fromto="-5 0 0 -4.6 0 0" size="0.7" material="hull"/>
      <geom class="visual" type="box" pos="-5.05 0 0" size="0.05 0.08 0.9" material="propeller"/>
      <geom class="visual" type="box" pos="-5.05 0 0" size="0.05 0.9 0.08" material="propeller"/>
      <!-- Fin i at the angle a_i = 0, 2pi/3, -2pi/3 around x from "up": plates in the plane of
           x and the radial direction, centre of pressure 4.5 m behind the centre, 1.5 m out. -->
      <geom class="visual" type="box" pos="-4.5 0 1.5" euler="0 0 0" size="0.45 0.04 0.5"
            material="fin"/>
      <geom class="visual" type="box" pos="-4.5 -1.299038105676658 -0.75" euler="2.0943951023931953 0 0"
            size="0.45 0.04 0.5" material="fin"/>
      <geom class="visual" type="box" pos="-4.5 1.299038105676658 -0.75" euler="-2.0943951023931953 0 0"
            size="0.45 0.04 0.5" material="fin"/>
      <geom class="collision" type="box" pos="-4.5 0 1.5" euler="0 0 0" size="0.45 0.04 0.5"/>
      <geom class="collision" type="box" pos="-4.5 -1.299038105676658 -0.75"
            euler="2.0943951023931953 0 0" size="0.45 0.04 0.5"/>
      <geom class="collision" type="box" pos="-4.5 1.299038105676658 -0.75"
            euler="-2.0943951023931953 0 0" size="0.45 0.04 0.5"/>
      <site name="propeller" pos="-5 0 0" size="0.1" group="5"/>
      <site name="fin1" class="fin_site" pos="-4.5 0 1.5"/>
      <site name="fin2" class="fin_site" pos="-4.5 -1.299038105676658 -0.75"/>
      <site name="fin3" class="fin_site" pos="-4.5 1.299038105676658 -0.75"/>
    </body>

    <!-- The target pose (a leader moving along the wanted path); the env moves it. Visual only. -->
    <body name="target" mocap="true" pos="0 0 -5">
      <geom class="visual" type="sphere" size="0.5" material="target"/>
      <geom class="visual" type="capsule" fromto="0 0 0 3 0 0" size="0.1" rgba="0.2 0.9 0.3 0.7"/>
    </body>
  </worldbody>

  <!-- Propeller: ctrl = u0|u0|, thrust m*p1*ctrl along +x. Fin i: ctrl = v|v| sin(u_i) (m^2/s^2,
       refreshed every step), lift -k*ctrl along the fin's normal n_i (book frame; T*n_i here),
       applied at the fin's site so that MuJoCo itself adds the torque q_i ^ f_i of (4.3). -->
  <actuator>
    <motor name="propeller" site="propeller" gear="62831.85307179586 0 0 0 0 0" ctrlrange="-4 4"/>
    <motor name="fin1" site="fin1" gear="0.0 479383.76788110915 0.0 0 0 0"
           ctrlrange="-5.4863649192872215 5.4863649192872215"/>
    <motor name="fin2" site="fin2" gear="0.0 -239691.88394055446 415158.5211469432 0 0 0"
           ctrlrange="-5.4863649192872215 5.4863649192872215"/>
    <motor name="fin3" site="fin3" gear="0.0 -239691.88394055446 -415158.5211469432 0 0 0"
           ctrlrange="-5.4863649192872215 5.4863649192872215"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>

  <!-- At rest 5 m deep, all inputs zero: an equilibrium (gravcomp = buoyancy). -->
  <keyframe>
    <key name="rest" qpos="0 0 -5 1 0 0 0" ctrl="0 0 0 0"/>
  </keyframe>
</mujoco>
