<!--
  KUKA LBR iiwa 14 R820, written for mjgolf.

  Sources of the numbers (the text and structure of this file are our own):
  * Kinematics: KUKA "LBR iiwa 7 R800, LBR iiwa 14 R820 Specification" (Spez LBR iiwa V7),
    link offsets d1 = 0.360 m (0.1575 + 0.2025), d3 = 0.420 m (0.2045 + 0.2155),
    d5 = 0.400 m (0.1845 + 0.2155), d7 = 0.126 m (0.081 + 0.045, media flange).
  * Joint limits (deg): A1 +-170, A2 +-120, A3 +-170, A4 +-120, A5 +-170, A6 +-120, A7 +-175 and
    maximum torques (N m) 320, 320, 176, 176, 110, 40, 40, from the same specification.
  * Masses, centres of mass and principal inertias: the identified values published with
    Drake's iiwa14 model (RobotLocomotion/drake, manipulation/models/iiwa_description),
    re-expressed here in body frames that are aligned with the world at q = 0.
  All bodies are axis-aligned at q = 0: the arm points straight up (z), joints 1/3/5/7 turn
  about +z, joints 2/6 about +y and joint 4 about -y, as on the real robot.

  Collision geometry is primitives (capsules and cylinders) so that MJX can collide it; the
  visual geoms are separate, in group 2, and collide with nothing.

  Armature is small on purpose: the paper commands the wrist at about -50 rad/s during the
  strike, far beyond the real robot's 2.36 rad/s, so the wrist is modelled as a light direct drive.
-->
<mujoco model="iiwa14">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="iiwa">
      <joint axis="0 0 1" damping="0.5"/>
      <position kp="2000" kv="200" inheritrange="1"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" material="orange"/>
      </default>
      <default class="collision">
        <!-- The robot collides with the ball only (conaffinity 1 matches the ball's contype 1). -->
        <geom group="3" contype="0" conaffinity="1" density="0" condim="1"/>
      </default>
      <!-- One class per joint: its range, armature and actuator limits are written here only. -->
      <default class="joint1">
        <joint range="-2.96706 2.96706" armature="0.05"/>
        <position forcerange="-320 320"/>
      </default>
      <default class="joint2">
        <joint axis="0 1 0" range="-2.0944 2.0944" armature="0.05"/>
        <position forcerange="-320 320"/>
      </default>
      <default class="joint3">
        <joint range="-2.96706 2.96706" armature="0.02"/>
        <position forcerange="-176 176" kp="1000" kv="100"/>
      </default>
      <default class="joint4">
        <joint axis="0 -1 0" range="-2.0944 2.0944" armature="0.02"/>
        <position forcerange="-176 176" kp="1000" kv="100"/>
      </default>
      <default class="joint5">
        <joint range="-2.96706 2.96706" armature="0.005"/>
        <position forcerange="-110 110" kp="300" kv="20"/>
      </default>
      <default class="joint6">
        <joint axis="0 1 0" range="-2.0944 2.0944" armature="0.005"/>
        <position forcerange="-40 40" kp="200" kv="10"/>
      </default>
      <default class="joint7">
        <joint range="-3.05433 3.05433" armature="0.005"/>
        <position forcerange="-40 40" kp="100" kv="5"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="orange" rgba="0.95 0.45 0.1 1"/>
    <material name="grey" rgba="0.55 0.55 0.58 1"/>
    <material name="dark" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="iiwa">
      <!-- Drake: mass 5 kg, com (-0.1, 0, 0.07), inertia diag (0.05, 0.06, 0.03). -->
      <inertial pos="-0.1 0 0.07" mass="5" diaginertia="0.05 0.06 0.03"/>
      <geom class="visual" type="cylinder" size="0.09 0.075" pos="0 0 0.075" material="grey"/>
      <geom class="collision" type="cylinder" size="0.09 0.075" pos="0 0 0.075"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial pos="0 -0.03 0.12" mass="5.76" diaginertia="0.033 0.0333 0.0123"/>
        <joint name="joint1" class="joint1"/>
        <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 0.2025" size="0.07"/>
        <geom class="collision" type="capsule" fromto="0 0 0.02 0 0 0.2025" size="0.07"/>
        <body name="link2" pos="0 0 0.2025">
          <inertial pos="-0.0003 0.042 0.059" mass="6.35" diaginertia="0.0305 0.011 0.0304"/>
          <joint name="joint2" class="joint2"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 0 0.2045" size="0.07" material="grey"/>
          <geom class="collision" type="capsule" fromto="0 0 0 0 0 0.2045" size="0.07"/>
          <body name="link3" pos="0 0 0.2045">
            <inertial pos="0 0.03 0.13" mass="3.5" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" class="joint3"/>
            <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.065"/>
            <geom class="collision" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.065"/>
            <body name="link4" pos="0 0 0.2155">
              <inertial pos="0 -0.034 0.067" mass="3.5" diaginertia="0.017 0.006 0.0164"/>
              <joint name="joint4" class="joint4"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0 0 0.1845" size="0.065" material="grey"/>
              <geom class="collision" type="capsule" fromto="0 0 0 0 0 0.1845" size="0.065"/>
              <body name="link5" pos="0 0 0.1845">
                <inertial pos="-0.0001 -0.021 0.076" mass="3.5" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" class="joint5"/>
                <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.06"/>
                <geom class="collision" type="capsule" fromto="0 0 0.02 0 0 0.2155" size="0.06"/>
                <body name="link6" pos="0 0 0.2155">
                  <inertial pos="0 0.0004 0.0006" mass="1.8" diaginertia="0.0049 0.0036 0.0047"/>
                  <joint name="joint6" class="joint6"/>
                  <geom class="visual" type="sphere" size="0.065" material="grey"/>
                  <geom class="collision" type="sphere" size="0.065"/>
                  <body name="link7" pos="0 0 0.081">
                    <inertial pos="0 0 0.02" mass="1.2" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" class="joint7"/>
                    <geom class="visual" type="cylinder" size="0.045 0.0225" pos="0 0 0.0225" material="dark"/>
                    <geom class="collision" type="cylinder" size="0.045 0.0225" pos="0 0 0.0225"/>
                    <!-- Media flange: 0.045 m above the link7 origin (d7 = 0.126 m from joint 6). -->
                    <site name="attachment_site" pos="0 0 0.045" size="0.01" group="4"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="actuator1" joint="joint1" class="joint1"/>
    <position name="actuator2" joint="joint2" class="joint2"/>
    <position name="actuator3" joint="joint3" class="joint3"/>
    <position name="actuator4" joint="joint4" class="joint4"/>
    <position name="actuator5" joint="joint5" class="joint5"/>
    <position name="actuator6" joint="joint6" class="joint6"/>
    <position name="actuator7" joint="joint7" class="joint7"/>
  </actuator>

  <keyframe>
    <!-- Ready pose of mjgolf: the club held up and to the side, clear of the ball. -->
    <key name="home" qpos="0.6 -0.3 0.6 1.2 -0.2 -1.3 -1.0" ctrl="0.6 -0.3 0.6 1.2 -0.2 -1.3 -1.0"/>
  </keyframe>
</mujoco>
