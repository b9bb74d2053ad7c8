<!-- The free parallelepiped of Jaulin, "Mobile robotics: Inertial" (2024), ex. 16-17: a uniform
     box a x b x c = 0.4 x 1 x 3 m, m = 1 kg, no gravity, with three reaction torques.
     MuJoCo frames (z up); models/parallelepiped.py (ParallelepipedParams) is the one source of
     every number written here. -->
<mujoco model="parallelepiped">
  <compiler autolimits="true" angle="radian"/>
  <!-- RK4: a torque-free tumble conserves energy and angular momentum only with an integrator
       that does not damp it (implicitfast damps it by ~(h|w|)^2 a step); RK4 at 0.01 s follows
       the book's Euler equation (4.1) to ~1e-9 and keeps E_K to ~1e-12 (tests). -->
  <option timestep="0.01" integrator="RK4" gravity="0 0 0"/>

  <!-- Its own world, not models/scene.xml: a night sky and a dark floor 2 m below without
       contacts (MJCF cannot override an included texture). -->
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048" offsamples="2"/>
    <map shadowclip="4"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.12 0.14 0.22" rgb2="0.0 0.0 0.02"
             width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.22 0.26" rgb2="0.26 0.28 0.32"
             width="512" height="512" mark="edge" markrgb="0.45 0.5 0.55"/>
    <material name="grid" texture="grid" texrepeat="20 20"/>
    <material name="hull" rgba="0.9 0.75 0.3 1"/>
    <material name="target" rgba="1 0.6 0.1 0.25"/>
  </asset>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="0.3 0.2 -1" castshadow="true"/>
    <!-- A far floor for orientation in videos only: nothing collides in this model. -->
    <geom name="floor" type="plane" size="40 40 0.1" pos="0 0 -2" material="grid" contype="0"
          conaffinity="0"/>

    <!-- The target attitude (visual only): a ghost box the env turns with the mocap body. -->
    <body name="target" mocap="true" pos="0 0 3">
      <geom class="visual" type="box" size="0.2 0.5 1.5" material="target"/>
    </body>

    <body name="vehicle" pos="0 0 3">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="-5.5 -5.5 2.5" xyaxes="1 -1 0 2.5 2.5 11"/>
      <site name="imu" pos="0 0 0" size="0.02" group="5"/>
      <!-- Mass from `mass`, inertia computed by MuJoCo from the box: compared with ex. 16.1. -->
      <geom name="hull" type="box" size="0.2 0.5 1.5" mass="1" material="hull" contype="0"
            conaffinity="0"/>
      <!-- Body axes (MuJoCo frame): x red, y green, z blue, to make the flips readable. -->
      <geom class="visual" type="capsule" fromto="0.2 0 0 0.7 0 0" size="0.03" rgba="0.9 0.1 0.1 1"/>
      <geom class="visual" type="capsule" fromto="0 0.5 0 0 1.0 0" size="0.03" rgba="0.1 0.8 0.1 1"/>
      <geom class="visual" type="capsule" fromto="0 0 1.5 0 0 2.0" size="0.03" rgba="0.1 0.3 0.9 1"/>
    </body>
  </worldbody>

  <!-- Reaction torques about the body axes, ctrl in [-1, 1]: action i is the book's torque about
       body axis i, i.e. MuJoCo's +x, -y, -z (gear signs), scaled by torque_max = 1 N m. -->
  <actuator>
    <motor name="torque_x" site="imu" gear="0 0 0 1 0 0" ctrlrange="-1 1"/>
    <motor name="torque_y" site="imu" gear="0 0 0 0 -1 0" ctrlrange="-1 1"/>
    <motor name="torque_z" site="imu" gear="0 0 0 0 0 -1" ctrlrange="-1 1"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framequat name="attitude" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
