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
    <key name="stand" qpos="-0.0116629 0.000147847 0.597809 0.999993 9.55232e-06 -0.00380742 9.43181e-06 1.88959e-05 -0.0415383 -0.620901 1.2095 -0.580856 0.0412667 -1.70503e-05 0.040905 -0.62093 1.20956 -0.580886 -0.0406691 -0.176631 0.226294 0.00152039 0.0361301 0.105794 -0.0172057 0.907601 -1.66531 0.0522002 -0.176816 -0.000472345 -0.311384 0.000156313 -0.508774 -1.52996 -0.0149125 -0.0892012 0.000153796"
         ctrl="9.01133e-07 -0.0406808 -0.619337 1.19798 -0.578639 0.0406808 5.94901e-07 0.040078 -0.619373 1.19805 -0.578675 -0.040078 -0.17663 0.225668 0.00153443 0.0207542 0.106237 -0.0160748 0.90741 -1.66729 0.0518825 -0.175277 -0.000190459 -0.312525 -3.76345e-18 -0.508759 -1.53104 -0.0146996 -0.0866567 0.000243874"/>
  </keyframe>
</mujoco>
