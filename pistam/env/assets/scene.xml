<!--
  The handover scene: the NAO-scale robot (robot.xml), a kneeling human partner who holds a red ball out in
  the right hand, and the floor. World frame: the ball's nominal position is above the origin at 0.56 m
  (above both of the robot's cameras); the human kneels at +x facing -x; the robot starts at -x facing +x.

  The human hand is a mocap body (the environment drifts it a little every step); the ball is a free body
  held by the weld `human_grip`. Each robot hand has a weld (`l_grip`, `r_grip`) that the environment
  activates only on a completed handover: a closed hand whose grasp point is within the grasp radius of the
  ball, while the human looks at the robot. The human's head turns (hinge `human_head_yaw`) with attention.
-->
<mujoco model="pistam_handover">
  <include file="robot.xml"/>

  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" integrator="implicitfast"/>
  <statistic center="-0.2 0 0.4" extent="1.0"/>

  <visual>
    <global offwidth="640" offheight="480" azimuth="120" elevation="-20"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.74 0.76 0.78"
             width="512" height="512"/>
    <!-- texrepeat 10 per metre: one checker square is 5 cm, the heat-map cell size. -->
    <material name="floor" texture="grid" texrepeat="10 10" texuniform="true" reflectance="0.05"/>
    <material name="skin" rgba="0.87 0.70 0.58 1"/>
    <material name="shirt" rgba="0.20 0.35 0.60 1"/>
    <material name="trousers" rgba="0.25 0.25 0.30 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="-0.5 -0.8 2.0" dir="0.3 0.4 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="floor"/>
    <camera name="overview" mode="targetbody" target="ball" pos="-0.55 -1.35 0.85"/>

    <!-- the human partner, kneeling at +x and facing the robot (-x) -->
    <body name="human" pos="0.36 0 0">
      <geom name="human_shin_l" type="capsule" fromto="0.02 0.1 0.06 0.42 0.1 0.06" size="0.055"
            material="trousers" contype="0" conaffinity="0"/>
      <geom name="human_shin_r" type="capsule" fromto="0.02 -0.1 0.06 0.42 -0.1 0.06" size="0.055"
            material="trousers" contype="0" conaffinity="0"/>
      <geom name="human_thigh_l" type="capsule" fromto="0.0 0.1 0.08 0.05 0.1 0.45" size="0.07"
            material="trousers" contype="0" conaffinity="0"/>
      <geom name="human_thigh_r" type="capsule" fromto="0.0 -0.1 0.08 0.05 -0.1 0.45" size="0.07"
            material="trousers" contype="0" conaffinity="0"/>
      <geom name="human_torso" type="capsule" fromto="0.05 0 0.5 0.03 0 0.82" size="0.15"
            material="shirt" contype="0" conaffinity="0"/>
      <geom name="human_upper_arm_r" type="capsule" fromto="0.02 -0.19 0.90 -0.12 -0.12 0.72"
            size="0.045" material="shirt" contype="0" conaffinity="0"/>
      <geom name="human_upper_arm_l" type="capsule" fromto="0.04 0.19 0.90 0.02 0.24 0.62"
            size="0.045" material="shirt" contype="0" conaffinity="0"/>
      <geom name="human_neck" type="capsule" fromto="0.03 0 0.96 0.03 0 1.02" size="0.05"
            material="skin" contype="0" conaffinity="0"/>
      <body name="human_head" pos="0.03 0 1.10">
        <joint name="human_head_yaw" type="hinge" axis="0 0 1" range="-1.6 1.6" damping="0.5"
               armature="0.01"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.01 0.01 0.01"/>
        <geom name="human_skull" type="sphere" size="0.1" material="skin" contype="0" conaffinity="0"/>
        <geom name="human_nose" type="capsule" fromto="-0.09 0 -0.01 -0.12 0 -0.02" size="0.015"
              material="skin" contype="0" conaffinity="0"/>
        <geom name="human_eye_l" type="sphere" pos="-0.085 0.035 0.02" size="0.014" rgba="0.1 0.1 0.1 1"
              contype="0" conaffinity="0"/>
        <geom name="human_eye_r" type="sphere" pos="-0.085 -0.035 0.02" size="0.014" rgba="0.1 0.1 0.1 1"
              contype="0" conaffinity="0"/>
      </body>
    </body>

    <!-- the human's right forearm and hand; drifted by the environment -->
    <body name="human_hand" mocap="true" pos="0.035 0 0.54">
      <geom name="human_forearm" type="capsule" fromto="0.02 0 0 0.24 -0.12 0.18" size="0.035"
            material="skin" contype="0" conaffinity="0"/>
      <geom name="human_palm" type="box" pos="0.0 0 0" size="0.03 0.04 0.012" material="skin"
            contype="0" conaffinity="0"/>
    </body>

    <body name="ball" pos="0 0 0.56">
      <freejoint name="ball"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1.8e-5 1.8e-5 1.8e-5"/>
      <geom name="ball" type="sphere" size="0.03" rgba="0.85 0.05 0.05 1" contype="1" conaffinity="1"
            friction="1 0.01 0.001"/>
    </body>
  </worldbody>

  <equality>
    <weld name="human_grip" body1="human_hand" body2="ball" relpose="-0.035 0 0.02 1 0 0 0"
          solref="0.01 1"/>
    <weld name="l_grip" body1="l_hand" body2="ball" relpose="0.04 0 0 1 0 0 0" active="false"
          solref="0.01 1"/>
    <weld name="r_grip" body1="r_hand" body2="ball" relpose="0.04 0 0 1 0 0 0" active="false"
          solref="0.01 1"/>
  </equality>

  <actuator>
    <position name="human_head_yaw" joint="human_head_yaw" kp="20" kv="2" ctrlrange="-1.6 1.6"/>
  </actuator>
</mujoco>
