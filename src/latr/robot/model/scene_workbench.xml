<!--
  Workbench scene: the HRP-2-like humanoid holding a hacksaw-like tool with both hands over a
  wooden bar lying on a workbench (paper IV-B, Fig. 7).

  - tool: free body (handle + bow frame + blade, 0.55 kg [E]); its frame origin is the middle of
    the blade's cutting edge (site tool_edge), x along the blade (push/pull direction of the
    stroke), z up (the tool is pressed along -z).
  - the hands hold the tool by weld equality constraints between the hand grasp sites and the
    tool's grip sites (grip_r, grip_l); wood reaction forces therefore pass through the wrist F/T
    sensors.
  - the wooden bar (45 mm square, lying along y) and the bench are static; only the blade collides
    with them.
  - keyframe "stand": half-sitting with slightly bent knees, hands on the tool, blade resting on
    the bar (solved by humanoid.solve_stand_keyframe, see docs/robot.md).
-->
<mujoco model="hrp2_like_workbench">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal" impratio="1">
    <flag warmstart="enable"/>
  </option>
  <size memory="8M"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <statistic center="0.3 0 0.8" extent="1.6"/>

  <include file="hrp2_like.xml"/>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="wood" rgba="0.78 0.6 0.38 1"/>
    <material name="bench" rgba="0.45 0.32 0.2 1"/>
    <material name="steel" rgba="0.75 0.77 0.8 1" specular="0.8" shininess="0.8"/>
    <material name="handle" rgba="0.7 0.15 0.12 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="1.5 -1.5 3.0" dir="-0.5 0.5 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="3"
          friction="1.0 0.02 0.001"/>

    <!-- workbench: 0.75 m high table (top 0.44 x 0.7 m); only the top collides -->
    <body name="bench" pos="0.55 0 0">
      <geom name="bench" type="box" size="0.22 0.35 0.02" pos="0 0 0.73" material="bench"
            contype="2" conaffinity="2"/>
      <geom type="box" size="0.025 0.025 0.355" pos="0.19 0.32 0.355" material="bench"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.355" pos="0.19 -0.32 0.355" material="bench"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.355" pos="-0.19 0.32 0.355" material="bench"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.355" pos="-0.19 -0.32 0.355" material="bench"
            contype="0" conaffinity="0"/>
    </body>
    <body name="wood" pos="0.40 0 0.7725">
      <geom name="wood" type="box" size="0.0225 0.15 0.0225" material="wood" contype="2"
            conaffinity="2" friction="0.35 0.005 0.0001" solref="0.01 1" solimp="0.9 0.95 0.001"/>
      <site name="wood_top" pos="0 0 0.0225" size="0.005"/>
    </body>

    <!-- hacksaw-like tool; origin = middle of the cutting edge -->
    <body name="tool" pos="0.40 0 0.795">
      <freejoint name="tool"/>
      <geom name="blade" type="box" size="0.15 0.0015 0.012" pos="0 0 0.012" material="steel"
            contype="2" conaffinity="2" mass="0.08" friction="0.35 0.005 0.0001" solref="0.01 1"
            solimp="0.9 0.95 0.001"/>
      <geom name="frame_top" type="capsule" fromto="-0.15 0 0.105 0.15 0 0.105" size="0.007"
            material="steel" contype="0" conaffinity="0" mass="0.12"/>
      <geom name="frame_front" type="capsule" fromto="0.15 0 0.01 0.15 0 0.105" size="0.007"
            material="steel" contype="0" conaffinity="0" mass="0.05"/>
      <geom name="frame_rear" type="capsule" fromto="-0.15 0 0.01 -0.15 0 0.105" size="0.007"
            material="steel" contype="0" conaffinity="0" mass="0.05"/>
      <geom name="handle" type="capsule" fromto="-0.16 0 0.035 -0.2 0 0.105" size="0.017"
            material="handle" contype="0" conaffinity="0" mass="0.25"/>
      <site name="tool_edge" pos="0 0 0" size="0.006"/>
      <site name="tool_tip" pos="0.15 0 0" size="0.006"/>
      <site name="tool_grip_r" pos="-0.18 0 0.07" quat="0.659283 0.323493 -0.651966 0.188784" size="0.008" group="3"/>
      <site name="tool_grip_l" pos="0.02 0 0.105" quat="0.653843 -0.25071 -0.698825 -0.145867" size="0.008" group="3"/>
    </body>

    <camera name="front" pos="1.9 -1.6 1.35" xyaxes="0.64 0.77 0 -0.22 0.18 0.96" fovy="45"/>
    <camera name="side" pos="0.3 -2.6 1.0" xyaxes="1 0 0 0 0.1 1" fovy="45"/>
  </worldbody>

  <equality>
    <weld name="grip_r" site1="rhand_tool" site2="tool_grip_r" solref="0.004 1"/>
    <weld name="grip_l" site1="lhand_tool" site2="tool_grip_l" solref="0.004 1"/>
  </equality>
  <keyframe>
    <key name="stand" qpos="-0.0114192 0.00179605 0.597808 0.999993 5.52174e-05 -0.0038262 7.15363e-06 1.96748e-05 -0.044967 -0.620193 1.20915 -0.581177 0.0445961 -1.61599e-05 0.0374757 -0.620595 1.20995 -0.581575 -0.0373389 -0.123249 0.230263 0.00130067 0.037621 0.116677 -0.0500317 0.888814 -1.69494 0.0564599 -0.194201 -0.000469453 -0.281575 -0.173837 -0.441039 -1.48047 -0.0100771 -0.0721439 0.000402785 0.396713 4.74803e-05 0.795135 0.999991 -0.000405637 -0.00408134 0.000478127"
         ctrl="7.07168e-07 -0.0439923 -0.618639 1.1976 -0.578954 0.0439923 3.87542e-07 0.0367655 -0.619072 1.19845 -0.579376 -0.0367653 -0.123246 0.229644 0.00131187 0.0220799 0.117212 -0.049064 0.888581 -1.69709 0.0561019 -0.192826 -0.000212576 -0.2826 -0.174533 -0.440968 -1.48144 -0.0103356 -0.0695003 0.000226011"/>
  </keyframe>
</mujoco>
