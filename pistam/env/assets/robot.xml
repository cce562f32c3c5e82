<!--
  A NAO V4-scale humanoid built from primitives (about 0.57 m tall).

  Kinematics follow the public NAO V4 description (ros-naoqi nao_description, BSD): HeadYaw 0.1265 m above
  the torso, shoulders at (0, +-0.098, 0.100), upper arm 0.105 m, forearm 0.05595 m, hand 0.05775 m,
  CameraTop at (0.05871, 0, 0.06364) pitched 1.2 deg, CameraBottom at (0.05071, 0, 0.01774) pitched
  39.7 deg, field of view 60.9 x 47.6 deg. Walking is out of scope: the legs are rigid and the base moves on
  the floor plane (x, y, yaw) under position control. Bodies of the arms and head are gravity compensated,
  so the position servos hold their targets without droop.
-->
<mujoco model="nao_v4_primitive">
  <default>
    <default class="nao">
      <geom contype="0" conaffinity="0" rgba="0.92 0.92 0.94 1"/>
      <joint damping="0.1" armature="0.01"/>
      <position kp="100" kv="2" forcerange="-30 30"/>
      <default class="nao_base_slide">
        <joint type="slide" damping="1" armature="1"/>
        <position kp="40000" kv="950" forcerange="-5000 5000"/>
      </default>
      <default class="nao_base_yaw">
        <joint type="hinge" axis="0 0 1" damping="0.5" armature="0.2"/>
        <position kp="2000" kv="50" forcerange="-1000 1000"/>
      </default>
      <default class="nao_finger">
        <joint type="hinge" damping="0.05" armature="0.001" range="0 1"/>
        <position kp="2" kv="0.08" ctrlrange="0 1" forcerange="-5 5"/>
        <geom type="box" size="0.022 0.006 0.004" rgba="0.35 0.35 0.38 1"/>
      </default>
      <default class="nao_trim">
        <geom rgba="0.95 0.55 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="nao">
      <joint name="base_x" class="nao_base_slide" axis="1 0 0" range="-1.2 0.3"/>
      <joint name="base_y" class="nao_base_slide" axis="0 1 0" range="-0.8 0.8"/>
      <joint name="base_yaw" class="nao_base_yaw" range="-3.1 3.1"/>
      <inertial pos="0 0 0.2" mass="3.0" diaginertia="0.05 0.05 0.02"/>
      <!-- rigid legs and feet -->
      <geom name="l_thigh" type="capsule" fromto="0 0.05 0.248 0 0.05 0.148" size="0.03"/>
      <geom name="l_tibia" type="capsule" fromto="0 0.05 0.148 0 0.05 0.045" size="0.028"/>
      <geom name="l_foot" type="box" pos="0.02 0.05 0.015" size="0.08 0.04 0.015"/>
      <geom name="r_thigh" type="capsule" fromto="0 -0.05 0.248 0 -0.05 0.148" size="0.03"/>
      <geom name="r_tibia" type="capsule" fromto="0 -0.05 0.148 0 -0.05 0.045" size="0.028"/>
      <geom name="r_foot" type="box" pos="0.02 -0.05 0.015" size="0.08 0.04 0.015"/>
      <site name="base_site" pos="0 0 0" size="0.01"/>

      <body name="torso" pos="0 0 0.3335">
        <inertial pos="0 0 0.04" mass="1.05" diaginertia="0.006 0.005 0.003"/>
        <geom name="torso" type="box" pos="-0.005 0 0.045" size="0.05 0.065 0.085"/>
        <geom name="chest" class="nao_trim" type="cylinder" pos="0.047 0 0.06" size="0.03 0.004"
              euler="0 90 0"/>
        <geom name="pelvis" type="box" pos="0 0 -0.06" size="0.04 0.07 0.03"/>

        <body name="head_yaw_link" pos="0 0 0.1265" gravcomp="1">
          <joint name="head_yaw" axis="0 0 1" range="-2.0857 2.0857"/>
          <inertial pos="0 0 0.01" mass="0.06" diaginertia="1e-4 1e-4 1e-4"/>
          <geom name="neck" type="cylinder" pos="0 0 0.005" size="0.02 0.015"/>
          <body name="head" gravcomp="1">
            <joint name="head_pitch" axis="0 1 0" range="-0.672 0.515"/>
            <inertial pos="0 0 0.05" mass="0.6" diaginertia="1.5e-3 1.5e-3 1.2e-3"/>
            <geom name="skull" type="sphere" pos="0 0 0.058" size="0.062"/>
            <geom name="l_ear" class="nao_trim" type="cylinder" pos="0 0.062 0.05" size="0.025 0.006"
                  euler="90 0 0"/>
            <geom name="r_ear" class="nao_trim" type="cylinder" pos="0 -0.062 0.05" size="0.025 0.006"
                  euler="90 0 0"/>
            <geom name="l_eye" type="sphere" pos="0.052 0.024 0.045" size="0.012" rgba="0.2 0.6 0.9 1"/>
            <geom name="r_eye" type="sphere" pos="0.052 -0.024 0.045" size="0.012" rgba="0.2 0.6 0.9 1"/>
            <!-- MuJoCo cameras look along their -z axis; x-y axes below put -z forward, pitched down. -->
            <camera name="camera_top" pos="0.05871 0 0.06364" fovy="47.64"
                    xyaxes="0 -1 0 0.020942 0 0.999781"/>
            <camera name="camera_bottom" pos="0.05071 0 0.01774" fovy="47.64"
                    xyaxes="0 -1 0 0.638768 0 0.769400"/>
          </body>
        </body>

        <body name="l_upper_arm" pos="0 0.098 0.100" gravcomp="1">
          <joint name="l_shoulder_pitch" axis="0 1 0" range="-2.0857 2.0857"/>
          <joint name="l_shoulder_roll" axis="0 0 1" range="-0.3142 1.3265"/>
          <inertial pos="0.05 0 0" mass="0.16" diaginertia="1e-4 3e-4 3e-4"/>
          <geom name="l_shoulder" class="nao_trim" type="sphere" size="0.03"/>
          <geom name="l_upper_arm" type="capsule" fromto="0 0 0 0.105 0 0" size="0.022"/>
          <body name="l_forearm" pos="0.105 0.015 0" gravcomp="1">
            <joint name="l_elbow_yaw" axis="1 0 0" range="-2.0857 2.0857"/>
            <joint name="l_elbow_roll" axis="0 0 1" range="-1.5446 -0.0349"/>
            <inertial pos="0.05 0 0" mass="0.12" diaginertia="5e-5 2e-4 2e-4"/>
            <geom name="l_forearm" type="capsule" fromto="0 0 0 0.05595 0 0" size="0.02"/>
            <body name="l_hand" pos="0.05595 0 0" gravcomp="1">
              <inertial pos="0.03 0 0" mass="0.18" diaginertia="5e-5 8e-5 8e-5"/>
              <geom name="l_palm" type="box" pos="0.02 0 0" size="0.022 0.018 0.012"/>
              <site name="l_grasp" pos="0.04 0 0" size="0.008" rgba="0 1 0 0.4"/>
              <body name="l_finger_upper" pos="0.035 0 0.012" gravcomp="1">
                <joint name="l_finger_upper" class="nao_finger" axis="0 1 0"/>
                <geom name="l_finger_upper" class="nao_finger" pos="0.02 0 0"/>
              </body>
              <body name="l_finger_lower" pos="0.035 0 -0.012" gravcomp="1">
                <joint name="l_finger_lower" class="nao_finger" axis="0 -1 0"/>
                <geom name="l_finger_lower" class="nao_finger" pos="0.02 0 0"/>
              </body>
            </body>
          </body>
        </body>

        <body name="r_upper_arm" pos="0 -0.098 0.100" gravcomp="1">
          <joint name="r_shoulder_pitch" axis="0 1 0" range="-2.0857 2.0857"/>
          <joint name="r_shoulder_roll" axis="0 0 1" range="-1.3265 0.3142"/>
          <inertial pos="0.05 0 0" mass="0.16" diaginertia="1e-4 3e-4 3e-4"/>
          <geom name="r_shoulder" class="nao_trim" type="sphere" size="0.03"/>
          <geom name="r_upper_arm" type="capsule" fromto="0 0 0 0.105 0 0" size="0.022"/>
          <body name="r_forearm" pos="0.105 -0.015 0" gravcomp="1">
            <joint name="r_elbow_yaw" axis="1 0 0" range="-2.0857 2.0857"/>
            <joint name="r_elbow_roll" axis="0 0 1" range="0.0349 1.5446"/>
            <inertial pos="0.05 0 0" mass="0.12" diaginertia="5e-5 2e-4 2e-4"/>
            <geom name="r_forearm" type="capsule" fromto="0 0 0 0.05595 0 0" size="0.02"/>
            <body name="r_hand" pos="0.05595 0 0" gravcomp="1">
              <inertial pos="0.03 0 0" mass="0.18" diaginertia="5e-5 8e-5 8e-5"/>
              <geom name="r_palm" type="box" pos="0.02 0 0" size="0.022 0.018 0.012"/>
              <site name="r_grasp" pos="0.04 0 0" size="0.008" rgba="0 1 0 0.4"/>
              <body name="r_finger_upper" pos="0.035 0 0.012" gravcomp="1">
                <joint name="r_finger_upper" class="nao_finger" axis="0 1 0"/>
                <geom name="r_finger_upper" class="nao_finger" pos="0.02 0 0"/>
              </body>
              <body name="r_finger_lower" pos="0.035 0 -0.012" gravcomp="1">
                <joint name="r_finger_lower" class="nao_finger" axis="0 -1 0"/>
                <geom name="r_finger_lower" class="nao_finger" pos="0.02 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="base_x" class="nao_base_slide" joint="base_x" ctrlrange="-1.2 0.3"/>
    <position name="base_y" class="nao_base_slide" joint="base_y" ctrlrange="-0.8 0.8"/>
    <position name="base_yaw" class="nao_base_yaw" joint="base_yaw" ctrlrange="-3.1 3.1"/>
    <position name="head_yaw" class="nao" joint="head_yaw" ctrlrange="-2.0857 2.0857"/>
    <position name="head_pitch" class="nao" joint="head_pitch" ctrlrange="-0.672 0.515"/>
    <position name="l_shoulder_pitch" class="nao" joint="l_shoulder_pitch" ctrlrange="-2.0857 2.0857"/>
    <position name="l_shoulder_roll" class="nao" joint="l_shoulder_roll" ctrlrange="-0.3142 1.3265"/>
    <position name="l_elbow_yaw" class="nao" joint="l_elbow_yaw" ctrlrange="-2.0857 2.0857"/>
    <position name="l_elbow_roll" class="nao" joint="l_elbow_roll" ctrlrange="-1.5446 -0.0349"/>
    <position name="r_shoulder_pitch" class="nao" joint="r_shoulder_pitch" ctrlrange="-2.0857 2.0857"/>
    <position name="r_shoulder_roll" class="nao" joint="r_shoulder_roll" ctrlrange="-1.3265 0.3142"/>
    <position name="r_elbow_yaw" class="nao" joint="r_elbow_yaw" ctrlrange="-2.0857 2.0857"/>
    <position name="r_elbow_roll" class="nao" joint="r_elbow_roll" ctrlrange="0.0349 1.5446"/>
    <position name="l_finger_upper" class="nao_finger" joint="l_finger_upper"/>
    <position name="l_finger_lower" class="nao_finger" joint="l_finger_lower"/>
    <position name="r_finger_upper" class="nao_finger" joint="r_finger_upper"/>
    <position name="r_finger_lower" class="nao_finger" joint="r_finger_lower"/>
  </actuator>
</mujoco>
