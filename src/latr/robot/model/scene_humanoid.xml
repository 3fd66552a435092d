<!-- The HRP-2-like humanoid alone on a flat floor (no tool, no welds). -->
<mujoco model="hrp2_like_floor">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <include file="hrp2_like.xml"/>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="key" pos="1.5 -1.5 3.0" dir="-0.5 0.5 -1" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" contype="1" conaffinity="3"
          friction="1.0 0.02 0.001"/>
  </worldbody>
  <keyframe>
    <key name="stand" qpos="-0.0114192 0.00179605 0.597808 0.999993 5.52174e-05 -0.0038262 7.15363e-06 1.96748e-05 -0.044967 -0.620193 1.20915 -0.581177 0.0445961 -1.61599e-05 0.0374757 -0.620595 1.20995 -0.581575 -0.0373389 -0.123249 0.230263 0.00130067 0.037621 0.116677 -0.0500317 0.888814 -1.69494 0.0564599 -0.194201 -0.000469453 -0.281575 -0.173837 -0.441039 -1.48047 -0.0100771 -0.0721439 0.000402785"
         ctrl="7.07168e-07 -0.0439923 -0.618639 1.1976 -0.578954 0.0439923 3.87542e-07 0.0367655 -0.619072 1.19845 -0.579376 -0.0367653 -0.123246 0.229644 0.00131187 0.0220799 0.117212 -0.049064 0.888581 -1.69709 0.0561019 -0.192826 -0.000212576 -0.2826 -0.174533 -0.440968 -1.48144 -0.0103356 -0.0695003 0.000226011"/>
  </keyframe>
</mujoco>
