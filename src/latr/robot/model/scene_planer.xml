<!--
  Planer scene: the HRP-2-like humanoid holding a Japanese planer (kanna) with both hands on the
  edge of a board standing on a workbench (paper IV-C, Figs. 9-10).

  - tool: free body, a kanna of 70 mm blade width (sun-hachi): the oak block (dai, 270 x 90 x
    35 mm [E]) with the blade bedded at 38 deg; 0.85 kg [E]. Its frame origin is the mouth: the
    middle of the blade's edge in the plane of the sole (site tool_edge); x along the sole towards
    the head (kashira, away from the robot), z up. A kanna cuts on the pull, towards the body
    (-x). The sole runs from x = -0.19 m (tail, right hand) to +0.08 m (head, left hand).
  - the hands hold the tool by weld equality constraints between the hand grasp sites and the
    tool's grip sites (two grip blocks on the dai, a robot fixture; same places and frames as the
    hacksaw's grips of scene_workbench.xml, so that keyframe stand holds here too).
  - the board (12 mm thick, 320 mm long, standing on its edge, along x) and the bench are static;
    only the dai's sole collides with them.
  - keyframe "stand": the workbench scene's (same robot posture and tool pose; copied by
    scripts/regenerate_humanoid_xml.py, see docs/robot.md).
-->
<mujoco model="hrp2_like_planer">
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
    <material name="wood" rgba="0.86 0.72 0.5 1"/>
    <material name="oak" rgba="0.7 0.55 0.36 1"/>
    <material name="bench" rgba="0.45 0.32 0.2 1"/>
    <material name="steel" rgba="0.75 0.77 0.8 1" specular="0.8" shininess="0.8"/>
  </asset>

  <worldbody>
    <light name="key" pos="1.5 -1.5 3.0" dir="-0.5 0.5 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="3"
          friction="1.0 0.02 0.001"/>

    <!-- workbench: 0.75 m high table (top 0.44 x 0.7 m); only the top collides -->
    <body name="bench" pos="0.40 0 0">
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
    <!-- the board on its edge (held by a vice [not modelled]); its top face is planed -->
    <body name="board" pos="0.34 0 0.7725">
      <geom name="board" type="box" size="0.16 0.006 0.0225" material="wood" contype="2"
            conaffinity="2" friction="0.3 0.005 0.0001" solref="0.01 1" solimp="0.9 0.95 0.001"/>
      <site name="board_top" pos="0 0 0.0225" size="0.005"/>
    </body>

    <!-- kanna; origin = the mouth (middle of the blade's edge, in the sole's plane) -->
    <body name="tool" pos="0.40 0 0.795">
      <freejoint name="tool"/>
      <geom name="dai" type="box" size="0.135 0.045 0.0175" pos="-0.055 0 0.0175" material="oak"
            contype="2" conaffinity="2" mass="0.5" friction="0.3 0.005 0.0001" solref="0.01 1"
            solimp="0.9 0.95 0.001"/>
      <geom name="kanna_blade" type="box" size="0.045 0.035 0.004" pos="0.035 0 0.028"
            euler="0 -38 0" material="steel" contype="0" conaffinity="0" mass="0.3"/>
      <geom name="grip_block_r" type="box" size="0.02 0.02 0.0175" pos="-0.17 0 0.0525"
            material="oak" contype="0" conaffinity="0" mass="0.025"/>
      <geom name="grip_block_l" type="box" size="0.02 0.02 0.035" pos="0.02 0 0.07"
            material="oak" contype="0" conaffinity="0" mass="0.025"/>
      <site name="tool_edge" pos="0 0 0" size="0.006"/>
      <site name="tool_head" pos="0.08 0 0" size="0.006"/>
      <site name="tool_tail" pos="-0.19 0 0" size="0.006"/>
      <site name="tool_grip_r" pos="-0.18 0 0.07" quat="0.667175 0.315511 -0.652632 0.171472" size="0.008" group="3"/>
      <site name="tool_grip_l" pos="0.02 0 0.105" quat="0.616694 -0.233115 -0.711914 -0.241918" size="0.008" group="3"/>
    </body>

    <camera name="front" pos="1.9 -1.6 1.35" xyaxes="0.64 0.77 0 -0.22 0.18 0.96" fovy="45"/>
    <camera name="side" pos="0.3 -2.6 1.0" xyaxes="1 0 0 0 0.1 1" fovy="45"/>
  </worldbody>

  <equality>
    <weld name="grip_r" site1="rhand_tool" site2="tool_grip_r" solref="0.004 1"/>
    <weld name="grip_l" site1="lhand_tool" site2="tool_grip_l" solref="0.004 1"/>
  </equality>
  <keyframe>
    <key name="stand" qpos="-0.0116629 0.000147847 0.597809 0.999993 9.55232e-06 -0.00380742 9.43181e-06 1.88959e-05 -0.0415383 -0.620901 1.2095 -0.580856 0.0412667 -1.70503e-05 0.040905 -0.62093 1.20956 -0.580886 -0.0406691 -0.176631 0.226294 0.00152039 0.0361301 0.105794 -0.0172057 0.907601 -1.66531 0.0522002 -0.176816 -0.000472345 -0.311384 0.000156313 -0.508774 -1.52996 -0.0149125 -0.0892012 0.000153796 0.3967 -1.50905e-05 0.795135 0.999992 -0.000425878 -0.00407815 0.000356779"
         ctrl="9.01133e-07 -0.0406808 -0.619337 1.19798 -0.578639 0.0406808 5.94901e-07 0.040078 -0.619373 1.19805 -0.578675 -0.040078 -0.17663 0.225668 0.00153443 0.0207542 0.106237 -0.0160748 0.90741 -1.66729 0.0518825 -0.175277 -0.000190459 -0.312525 -3.76345e-18 -0.508759 -1.53104 -0.0146996 -0.0866567 0.000243874"/>
  </keyframe>
</mujoco>
