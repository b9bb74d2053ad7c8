<!-- The scene shared by the vehicles above ground (quadrotor, hexarotor, helicopter, rolling disk):
     render settings, the sky, the checker floor `floor` and the sun. Nothing here has mass, and
     only `floor` can touch anything: the vehicle's file holds all of its physics. A vehicle
     includes this file with <include file="scene.xml"/> at its top level (MuJoCo inserts the
     sections below where the include stands, the path relative to the including file; the floor
     and the sun belong to the world body, so they come first in the model wherever it stands)
     and defines the default class `scene` with its own figures:

       <default class="scene">
         <geom size="60 60 0.1"/>      the floor: half-sides (m) and grid spacing; contact options
         <material texrepeat="50 50"/> the checker's tiling over the floor
         <light pos="0 0 30"/>         the sun's position (it places the shadow map)
       </default>

     and its shadow box, <visual><map shadowclip="..."/></visual>, sized to the vehicle.
     The vehicle keeps what is its own: the target marker (a ghost of its wanted pose, shaped like
     it), the tracking camera `track` (a trackcom camera in the body `vehicle`, placed for its size).
     The torpedo (under water) and the free parallelepiped (a night sky, a far floor without
     contacts) have their own worlds in their files: MJCF cannot override an included texture or
     leave out an included element. -->
<mujoco model="scene">
  <visual>
    <global offwidth="1280" offheight="720"/>
    <!-- Software (Mesa) rendering: a 2048 shadow map and 2x multisampling keep a frame ~0.1 s. -->
    <quality shadowsize="2048" offsamples="2"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.1 0.15 0.25"
             width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.22 0.26 0.3" rgb2="0.3 0.34 0.38"
             width="512" height="512" mark="edge" markrgb="0.5 0.55 0.6"/>
    <material name="grid" class="scene" texture="grid"/>
  </asset>

  <worldbody>
    <light name="sun" class="scene" directional="true" dir="0.3 0.2 -1" castshadow="true"/>
    <!-- The crash test's floor: mjcf.vehicle_spec adds the `contacts` sensor on it. -->
    <geom name="floor" class="scene" type="plane" material="grid"/>
  </worldbody>
</mujoco>
