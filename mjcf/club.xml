<!--
  The golf club of mjgolf: a straight shaft along the flange axis, a short hosel and a
  box-shaped head whose flat face is the hitting surface.

  Mounting (fixed offset, our design; the paper only says the gripper "is substituted with a
  fixed golf club"): the club frame coincides with the iiwa's media-flange frame
  (site `attachment_site`, 0.126 m beyond joint 6). In club coordinates:
  * shaft: from (0, 0, 0) to (0, 0, 0.30) m, radius 12 mm, 0.10 kg;
  * hosel: from (0, 0, 0.30) to (0.07, 0, 0.30) m, radius 10 mm;
  * head: a box centred at (0.10, 0, 0.30) m, half sizes (0.03, 0.015, 0.025) m, 0.25 kg
    (a driver head is 0.19 to 0.21 kg);
  * face: the head's -y side, centre (0.10, -0.015, 0.30) m. Site `club_face` sits there with
    +z along the outward face normal (-y of the club frame), +x along the club's +x.
  The face centre is 0.10 m from the joint-7 axis, so joint 7 turning at -50 rad/s (the paper's
  command) moves the face along its normal at 5 m/s; impact then launches the 2 g ball at about
  (1 + e) 5 = 9.9 m/s.
-->
<mujoco model="club">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="club">
      <default class="club_visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="club_collision">
        <geom group="3" contype="0" conaffinity="1" condim="1" density="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="steel" rgba="0.75 0.75 0.78 1"/>
    <material name="head" rgba="0.15 0.15 0.18 1"/>
    <material name="face" rgba="0.85 0.2 0.15 1"/>
  </asset>

  <worldbody>
    <body name="club" childclass="club">
      <!-- Shaft and hosel 0.10 kg, head 0.25 kg; the inertia is the sum of the solids below. -->
      <geom class="club_visual" name="shaft_visual" type="capsule" fromto="0 0 0 0 0 0.30" size="0.012" material="steel"/>
      <geom class="club_visual" type="capsule" fromto="0 0 0.30 0.07 0 0.30" size="0.01" material="steel"/>
      <geom class="club_visual" type="box" pos="0.10 0 0.30" size="0.03 0.015 0.025" material="head"/>
      <geom class="club_visual" type="box" pos="0.10 -0.0145 0.30" size="0.029 0.001 0.024" material="face"/>
      <geom class="club_collision" name="shaft" type="capsule" fromto="0 0 0 0 0 0.30" size="0.012" mass="0.08"/>
      <geom class="club_collision" name="hosel" type="capsule" fromto="0 0 0.30 0.07 0 0.30" size="0.01" mass="0.02"/>
      <!-- The club-ball contact parameters (restitution) are set on this geom by mjgolf.scene. -->
      <geom class="club_collision" name="club_head" type="box" pos="0.10 0 0.30" size="0.03 0.015 0.025" mass="0.25"
        priority="1"/>
      <site name="club_face" pos="0.10 -0.015 0.30" quat="0.70710678 0.70710678 0 0" size="0.005" group="4"/>
    </body>
  </worldbody>
</mujoco>
