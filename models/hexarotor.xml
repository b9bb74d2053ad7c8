<!-- The hexarotor of Jaulin, "Mobile robotics: Inertial" (2024), ex. 26, course parameters.
     MuJoCo frames (z up). The book's frames have z down: see models/frames.py for the map and
     models/hexarotor.py (HexarotorParams) for the one source of every number written here.
     Rotor i of the book at q(i) pushing along d(i) is the site rotor<i> at T q(i) with its z axis
     along T d(i), T = diag(1, -1, -1). -->
<mujoco model="hexarotor">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4: the dynamics are smooth (no contact in flight), so MuJoCo's RK4 (4th order for free
       bodies since MuJoCo 4.0) follows the book's equations (4.2) to ~2e-10 relative at the book's
       dt = 0.01 s over 10 s of tumbling flight; scripts/agreement.py prints the table. The
       platform of ex. 26.3 turns the body at up to 2.3 rad/s: h|ω| = 0.023 rad a step, well
       inside RK4's accuracy, where implicitfast would damp the tumbling (MUJOCO-NOTES). -->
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
    <!-- One colour per rotor (the quadrotor's for the four arm ends): 1 red (right end),
         2 black (rear), 3 green (left), 4 blue (front), 5 magenta (front, half arm),
         6 yellow (right, half arm). -->
    <material name="rotor1" rgba="0.85 0.15 0.15 0.85"/>
    <material name="rotor2" rgba="0.08 0.08 0.08 0.85"/>
    <material name="rotor3" rgba="0.15 0.7 0.2 0.85"/>
    <material name="rotor4" rgba="0.15 0.35 0.9 0.85"/>
    <material name="rotor5" rgba="0.8 0.2 0.8 0.85"/>
    <material name="rotor6" rgba="0.95 0.8 0.1 0.85"/>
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
      <!-- a rotor disc: its axis (the cylinder's z) along the rotor's force direction -->
      <default class="disc">
        <geom type="cylinder" size="0.3 0.015"/>
      </default>
      <!-- a pointer along +d(i), the direction of a positive force f_i, with a ball at its tip;
           short for rotors 5 and 6, whose d(i) runs along their arm towards rotors 4 and 1 -->
      <default class="pointer">
        <geom type="capsule" size="0.04"/>
      </default>
      <default class="tip">
        <geom type="sphere" size="0.075"/>
      </default>
    </default>
    <default class="collision">
      <geom group="3" rgba="0.5 0.5 0.5 0.3" density="0"/>
      <default class="rotor_guard">
        <geom type="cylinder" size="0.33 0.05"/>
      </default>
    </default>
    <default class="rotor_site">
      <site group="5" type="cylinder" size="0.05 0.01" rgba="1 1 0 1"/>
    </default>
  </default>

  <worldbody>
    <!-- The target pose (the docking platform); the env moves this mocap body. Visual only.
         Its arms show the target's body axes in the book's frame: x (forward), y (right). -->
    <body name="target" mocap="true" pos="0 0 2">
      <geom class="visual" type="box" size="0.4 0.4 0.03" material="target"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.9 0 0" size="0.03" rgba="1 0.6 0.1 0.8"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 -0.6 0" size="0.03" rgba="1 0.6 0.1 0.8"/>
    </body>

    <body name="vehicle" pos="0 0 2">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="10" diaginertia="10 10 20"/>
      <camera name="track" mode="trackcom" pos="-4 -4 2.4" xyaxes="1 -1 0 2.4 2.4 8"/>
      <site name="imu" pos="0 0 0" size="0.02" group="5"/>

      <geom name="hull" class="collision" type="box" size="0.25 0.25 0.1"/>
      <geom class="visual" type="box" size="0.23 0.23 0.09" material="hull"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 -1 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 -1 0 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 1 0" size="0.04" material="arm"/>
      <geom class="visual" type="capsule" fromto="0 0 0 1 0 0" size="0.04" material="arm"/>

      <!-- Rotor i: disc at T q(i) with its axis along T d(i), pointer along T d(i).
           Book q(i), d(i): 1 (0,1,0),(1,0,0); 2 (-1,0,0),(0,0,1); 3 (0,-1,0),(0,0,1);
           4 (1,0,0),(0,0,1); 5 (1/2,0,0),(1,0,0); 6 (0,1/2,0),(0,1,0). -->
      <geom class="disc" pos="0 -1 0" zaxis="1 0 0" material="rotor1"/>
      <geom class="disc" pos="-1 0 0" zaxis="0 0 -1" material="rotor2"/>
      <geom class="disc" pos="0 1 0" zaxis="0 0 -1" material="rotor3"/>
      <geom class="disc" pos="1 0 0" zaxis="0 0 -1" material="rotor4"/>
      <geom class="disc" pos="0.5 0 0" zaxis="1 0 0" size="0.22 0.015" material="rotor5"/>
      <geom class="disc" pos="0 -0.5 0" zaxis="0 -1 0" size="0.22 0.015" material="rotor6"/>
      <geom class="pointer" fromto="0 -1 0 0.35 -1 0" material="rotor1"/>
      <geom class="pointer" fromto="-1 0 0 -1 0 -0.35" material="rotor2"/>
      <geom class="pointer" fromto="0 1 0 0 1 -0.35" material="rotor3"/>
      <geom class="pointer" fromto="1 0 0 1 0 -0.35" material="rotor4"/>
      <geom class="pointer" fromto="0.5 0 0 0.62 0 0" material="rotor5"/>
      <geom class="pointer" fromto="0 -0.5 0 0 -0.62 0" material="rotor6"/>
      <geom class="tip" pos="0.35 -1 0" material="rotor1"/>
      <geom class="tip" pos="-1 0 -0.35" material="rotor2"/>
      <geom class="tip" pos="0 1 -0.35" material="rotor3"/>
      <geom class="tip" pos="1 0 -0.35" material="rotor4"/>
      <geom class="tip" pos="0.62 0 0" material="rotor5"/>
      <geom class="tip" pos="0 -0.62 0" material="rotor6"/>

      <geom class="rotor_guard" pos="0 -1 0" zaxis="1 0 0"/>
      <geom class="rotor_guard" pos="-1 0 0" zaxis="0 0 -1"/>
      <geom class="rotor_guard" pos="0 1 0" zaxis="0 0 -1"/>
      <geom class="rotor_guard" pos="1 0 0" zaxis="0 0 -1"/>
      <geom class="rotor_guard" pos="0.5 0 0" zaxis="1 0 0"/>
      <geom class="rotor_guard" pos="0 -0.5 0" zaxis="0 -1 0"/>

      <site name="rotor1" class="rotor_site" pos="0 -1 0" zaxis="1 0 0"/>
      <site name="rotor2" class="rotor_site" pos="-1 0 0" zaxis="0 0 -1"/>
      <site name="rotor3" class="rotor_site" pos="0 1 0" zaxis="0 0 -1"/>
      <site name="rotor4" class="rotor_site" pos="1 0 0" zaxis="0 0 -1"/>
      <site name="rotor5" class="rotor_site" pos="0.5 0 0" zaxis="1 0 0"/>
      <site name="rotor6" class="rotor_site" pos="0 -0.5 0" zaxis="0 -1 0"/>
    </body>
  </worldbody>

  <!-- ctrl = f_i (N), either sign: a force f_i along the site's z axis (T d(i)) at the site. -->
  <actuator>
    <motor name="rotor1" site="rotor1" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
    <motor name="rotor2" site="rotor2" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
    <motor name="rotor3" site="rotor3" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
    <motor name="rotor4" site="rotor4" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
    <motor name="rotor5" site="rotor5" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
    <motor name="rotor6" site="rotor6" gear="0 0 1 0 0 0" ctrlrange="-200 200"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>

  <!-- Exact hover: rotors 2 and 4 (d = (0, 0, 1), down in the book) each give f = -m g / 2 =
       -49.05 N, i.e. 49.05 N upwards; the others are idle. -->
  <keyframe>
    <key name="hover" qpos="0 0 2 1 0 0 0" ctrl="0 -49.05 0 -49.05 0 0"/>
  </keyframe>
</mujoco>
