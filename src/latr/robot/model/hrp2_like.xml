<!--
  HRP-2-like life-sized humanoid (30 DOF), MuJoCo model.

  Sources (see docs/robot.md for the full table):
  - [K04] HRP-2 published specifications (Kaneko et al., "Humanoid robot HRP-2", ICRA 2004):
    height 1539 mm, mass 58 kg, 30 DOF (6 per leg, 2 chest, 2 head, 6 per arm + 1 gripper each),
    joint ranges (recalled from the published joint-range table), 6-axis F/T sensors at wrists and
    ankles.
  - [E] estimate: link offsets consistent with the published height and the usual HRP-2 half-sitting
    posture (waist 0.649 m at hip -26 deg, knee 50 deg, ankle -24 deg), per-link masses that sum to
    58 kg, inertias from the link envelopes (uniform density), torque limits and reflected rotor
    inertias (armature) of harmonic-drive joints of this size.

  Frames: x forward, y left, z up; angles in degrees (compiler), keyframes in radians.
  Only the soles collide with the floor; robot links do not collide with each other or the scene.
  The file holds only the robot: scenes include it (scene_*.xml).
-->
<mujoco model="hrp2_like">
  <default>
    <default class="hrp2">
      <joint type="hinge" limited="true" damping="0.5" armature="0.1"/>
      <position ctrllimited="true" forcelimited="true" inheritrange="1"/>
      <geom contype="0" conaffinity="0" group="1" rgba="0.82 0.84 0.88 1"/>
      <site group="4" size="0.01"/>
      <default class="leg">
        <joint armature="0.35" damping="1.0"/>
        <position kp="3000" kv="300"/>
      </default>
      <default class="chest">
        <joint armature="0.35" damping="1.0"/>
        <position kp="3000" kv="300"/>
      </default>
      <default class="head">
        <joint armature="0.02" damping="0.1"/>
        <position kp="60" kv="1"/>
      </default>
      <default class="arm">
        <joint armature="0.12" damping="0.5"/>
        <position kp="900" kv="60"/>
      </default>
      <default class="wrist">
        <joint armature="0.05" damping="0.2"/>
        <position kp="300" kv="30"/>
      </default>
      <default class="gripper">
        <joint armature="0.01" damping="0.05"/>
        <position kp="20" kv="0.4"/>
      </default>
      <default class="blue">
        <geom rgba="0.20 0.33 0.62 1"/>
      </default>
      <default class="dark">
        <geom rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="sole">
        <geom type="box" contype="1" conaffinity="1" group="2" friction="1.0 0.02 0.001"
              condim="3" solref="0.004 1" rgba="0.25 0.25 0.28 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- WAIST: floating base. Origin at hip-pitch height [E]. -->
    <body name="waist" pos="0 0 0.649" childclass="hrp2">
      <freejoint name="root"/>
      <geom name="waist" type="box" size="0.085 0.115 0.13" pos="0 0 0.11" mass="11.0"
            class="blue"/>
      <site name="imu" pos="0 0 0.05"/>

      <!-- ===================== right leg ===================== -->
      <body name="rleg_link0" pos="0 -0.06 0">
        <joint name="r_hip_yaw" class="leg" axis="0 0 1" range="-45 30"/>
        <geom type="cylinder" size="0.045 0.03" pos="0 0 -0.0" mass="1.2"/>
        <body name="rleg_link1">
          <joint name="r_hip_roll" class="leg" axis="1 0 0" range="-35 28"/>
          <geom type="box" size="0.05 0.045 0.04" mass="1.0" class="dark"/>
          <body name="rleg_link2">
            <joint name="r_hip_pitch" class="leg" axis="0 1 0" range="-125 42"/>
            <geom type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.062" mass="3.5"/>
            <body name="rleg_link3" pos="0 0 -0.30">
              <joint name="r_knee" class="leg" axis="0 1 0" range="-2 150"/>
              <geom type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.055" mass="2.2"/>
              <body name="rleg_link4" pos="0 0 -0.30">
                <joint name="r_ankle_pitch" class="leg" axis="0 1 0" range="-75 42"/>
                <geom type="box" size="0.04 0.04 0.035" mass="0.5" class="dark"/>
                <body name="rleg_link5">
                  <joint name="r_ankle_roll" class="leg" axis="1 0 0" range="-20 35"/>
                  <geom type="box" size="0.07 0.05 0.02" pos="0 0 -0.06" mass="0.7"
                        class="blue"/>
                  <geom name="rsole" class="sole" size="0.12 0.068 0.0125" pos="0.015 0 -0.0925"
                        mass="0.6"/>
                  <site name="rankle_ft" pos="0 0 -0.04"/>
                  <site name="rfoot_sole" pos="0.015 0 -0.105"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== left leg ===================== -->
      <body name="lleg_link0" pos="0 0.06 0">
        <joint name="l_hip_yaw" class="leg" axis="0 0 1" range="-30 45"/>
        <geom type="cylinder" size="0.045 0.03" mass="1.2"/>
        <body name="lleg_link1">
          <joint name="l_hip_roll" class="leg" axis="1 0 0" range="-28 35"/>
          <geom type="box" size="0.05 0.045 0.04" mass="1.0" class="dark"/>
          <body name="lleg_link2">
            <joint name="l_hip_pitch" class="leg" axis="0 1 0" range="-125 42"/>
            <geom type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.062" mass="3.5"/>
            <body name="lleg_link3" pos="0 0 -0.30">
              <joint name="l_knee" class="leg" axis="0 1 0" range="-2 150"/>
              <geom type="capsule" fromto="0 0 -0.03 0 0 -0.27" size="0.055" mass="2.2"/>
              <body name="lleg_link4" pos="0 0 -0.30">
                <joint name="l_ankle_pitch" class="leg" axis="0 1 0" range="-75 42"/>
                <geom type="box" size="0.04 0.04 0.035" mass="0.5" class="dark"/>
                <body name="lleg_link5">
                  <joint name="l_ankle_roll" class="leg" axis="1 0 0" range="-35 20"/>
                  <geom type="box" size="0.07 0.05 0.02" pos="0 0 -0.06" mass="0.7"
                        class="blue"/>
                  <geom name="lsole" class="sole" size="0.12 0.068 0.0125" pos="0.015 0 -0.0925"
                        mass="0.6"/>
                  <site name="lankle_ft" pos="0 0 -0.04"/>
                  <site name="lfoot_sole" pos="0.015 0 -0.105"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== chest and head ===================== -->
      <body name="chest_link0" pos="0.032 0 0.3507">
        <joint name="chest_yaw" class="chest" axis="0 0 1" range="-45 45"/>
        <geom type="cylinder" size="0.06 0.03" mass="0.5" class="dark"/>
        <body name="chest_link1">
          <joint name="chest_pitch" class="chest" axis="0 1 0" range="-5 60"/>
          <geom name="chest" type="box" size="0.11 0.16 0.13" pos="-0.01 0 0.13" mass="11.0"
                class="blue"/>
          <geom name="backpack" type="box" size="0.07 0.13 0.12" pos="-0.18 0 0.13" mass="4.5"
                class="dark"/>
          <body name="head_link0" pos="-0.007 0 0.2587">
            <joint name="head_yaw" class="head" axis="0 0 1" range="-45 45"/>
            <geom type="cylinder" size="0.03 0.02" mass="0.3" class="dark"/>
            <body name="head_link1">
              <joint name="head_pitch" class="head" axis="0 1 0" range="-30 45"/>
              <geom name="head" type="box" size="0.095 0.085 0.1" pos="0.015 0 0.12" mass="1.5"/>
              <geom name="visor" type="box" size="0.01 0.07 0.035" pos="0.105 0 0.13" mass="0.2"
                    class="dark"/>
            </body>
          </body>

          <!-- ===================== right arm ===================== -->
          <body name="rarm_link0" pos="0.008 -0.25 0.181">
            <joint name="r_shoulder_pitch" class="arm" axis="0 1 0" range="-180 60"/>
            <geom type="sphere" size="0.055" mass="1.0" class="blue"/>
            <body name="rarm_link1">
              <joint name="r_shoulder_roll" class="arm" axis="1 0 0" range="-95 10"/>
              <geom type="box" size="0.035 0.035 0.035" pos="0 0 -0.04" mass="0.8" class="dark"/>
              <body name="rarm_link2">
                <joint name="r_shoulder_yaw" class="arm" axis="0 0 1" range="-92 92"/>
                <geom type="capsule" fromto="0 0 -0.06 0 0 -0.22" size="0.045" mass="1.2"/>
                <body name="rarm_link3" pos="0 0 -0.25">
                  <joint name="r_elbow" class="arm" axis="0 1 0" range="-137 0"/>
                  <geom type="capsule" fromto="0 0 -0.02 0 0 -0.22" size="0.04" mass="0.8"/>
                  <body name="rarm_link4" pos="0 0 -0.25">
                    <joint name="r_wrist_yaw" class="wrist" axis="0 0 1" range="-92 92"/>
                    <geom type="cylinder" size="0.035 0.015" mass="0.4" class="dark"/>
                    <body name="rhand">
                      <joint name="r_wrist_pitch" class="wrist" axis="0 1 0" range="-90 90"/>
                      <site name="rwrist_ft" pos="0 0 -0.03"/>
                      <geom type="cylinder" size="0.035 0.01" pos="0 0 -0.03" mass="0.1"
                            class="dark"/>
                      <geom name="rpalm" type="box" size="0.03 0.045 0.05" pos="0 0 -0.09"
                            mass="0.4"/>
                      <site name="rhand_tool" pos="0 0 -0.12" group="3"/>
                      <body name="rhand_finger" pos="0 -0.04 -0.1">
                        <joint name="r_gripper" class="gripper" axis="1 0 0" range="-16 60"/>
                        <geom type="box" size="0.025 0.008 0.035" pos="0 0 -0.03" mass="0.1"
                              class="dark"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>

          <!-- ===================== left arm ===================== -->
          <body name="larm_link0" pos="0.008 0.25 0.181">
            <joint name="l_shoulder_pitch" class="arm" axis="0 1 0" range="-180 60"/>
            <geom type="sphere" size="0.055" mass="1.0" class="blue"/>
            <body name="larm_link1">
              <joint name="l_shoulder_roll" class="arm" axis="1 0 0" range="-10 95"/>
              <geom type="box" size="0.035 0.035 0.035" pos="0 0 -0.04" mass="0.8" class="dark"/>
              <body name="larm_link2">
                <joint name="l_shoulder_yaw" class="arm" axis="0 0 1" range="-92 92"/>
                <geom type="capsule" fromto="0 0 -0.06 0 0 -0.22" size="0.045" mass="1.2"/>
                <body name="larm_link3" pos="0 0 -0.25">
                  <joint name="l_elbow" class="arm" axis="0 1 0" range="-137 0"/>
                  <geom type="capsule" fromto="0 0 -0.02 0 0 -0.22" size="0.04" mass="0.8"/>
                  <body name="larm_link4" pos="0 0 -0.25">
                    <joint name="l_wrist_yaw" class="wrist" axis="0 0 1" range="-92 92"/>
                    <geom type="cylinder" size="0.035 0.015" mass="0.4" class="dark"/>
                    <body name="lhand">
                      <joint name="l_wrist_pitch" class="wrist" axis="0 1 0" range="-90 90"/>
                      <site name="lwrist_ft" pos="0 0 -0.03"/>
                      <geom type="cylinder" size="0.035 0.01" pos="0 0 -0.03" mass="0.1"
                            class="dark"/>
                      <geom name="lpalm" type="box" size="0.03 0.045 0.05" pos="0 0 -0.09"
                            mass="0.4"/>
                      <site name="lhand_tool" pos="0 0 -0.12" group="3"/>
                      <body name="lhand_finger" pos="0 0.04 -0.1">
                        <joint name="l_gripper" class="gripper" axis="1 0 0" range="-60 16"/>
                        <geom type="box" size="0.025 0.008 0.035" pos="0 0 -0.03" mass="0.1"
                              class="dark"/>
                      </body>
                    </body>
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
    <position name="r_hip_yaw" joint="r_hip_yaw" class="leg" forcerange="-90 90"/>
    <position name="r_hip_roll" joint="r_hip_roll" class="leg" forcerange="-180 180"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" class="leg" forcerange="-220 220"/>
    <position name="r_knee" joint="r_knee" class="leg" forcerange="-300 300"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" class="leg" forcerange="-180 180"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" class="leg" forcerange="-120 120"/>
    <position name="l_hip_yaw" joint="l_hip_yaw" class="leg" forcerange="-90 90"/>
    <position name="l_hip_roll" joint="l_hip_roll" class="leg" forcerange="-180 180"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" class="leg" forcerange="-220 220"/>
    <position name="l_knee" joint="l_knee" class="leg" forcerange="-300 300"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" class="leg" forcerange="-180 180"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" class="leg" forcerange="-120 120"/>
    <position name="chest_yaw" joint="chest_yaw" class="chest" forcerange="-110 110"/>
    <position name="chest_pitch" joint="chest_pitch" class="chest" forcerange="-220 220"/>
    <position name="head_yaw" joint="head_yaw" class="head" forcerange="-10 10"/>
    <position name="head_pitch" joint="head_pitch" class="head" forcerange="-10 10"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="arm" forcerange="-100 100"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="arm" forcerange="-100 100"/>
    <position name="r_shoulder_yaw" joint="r_shoulder_yaw" class="arm" forcerange="-60 60"/>
    <position name="r_elbow" joint="r_elbow" class="arm" forcerange="-80 80"/>
    <position name="r_wrist_yaw" joint="r_wrist_yaw" class="wrist" forcerange="-30 30"/>
    <position name="r_wrist_pitch" joint="r_wrist_pitch" class="wrist" forcerange="-30 30"/>
    <position name="r_gripper" joint="r_gripper" class="gripper" forcerange="-10 10"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="arm" forcerange="-100 100"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="arm" forcerange="-100 100"/>
    <position name="l_shoulder_yaw" joint="l_shoulder_yaw" class="arm" forcerange="-60 60"/>
    <position name="l_elbow" joint="l_elbow" class="arm" forcerange="-80 80"/>
    <position name="l_wrist_yaw" joint="l_wrist_yaw" class="wrist" forcerange="-30 30"/>
    <position name="l_wrist_pitch" joint="l_wrist_pitch" class="wrist" forcerange="-30 30"/>
    <position name="l_gripper" joint="l_gripper" class="gripper" forcerange="-10 10"/>
  </actuator>

  <sensor>
    <force name="rwrist_force" site="rwrist_ft"/>
    <torque name="rwrist_torque" site="rwrist_ft"/>
    <force name="lwrist_force" site="lwrist_ft"/>
    <torque name="lwrist_torque" site="lwrist_ft"/>
    <force name="rankle_force" site="rankle_ft"/>
    <torque name="rankle_torque" site="rankle_ft"/>
    <force name="lankle_force" site="lankle_ft"/>
    <torque name="lankle_torque" site="lankle_ft"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
  </sensor>
</mujoco>
