<?xml version="1.0"?>
<!-- A hinge leader with three followers: a hinge (multiplier and offset), a slider and a
     follower of a follower (collapsed onto the leader). -->
<robot name="mimic">
  <link name="base"/>
  <link name="arm"/>
  <link name="finger_a"/>
  <link name="finger_b"/>
  <link name="finger_c"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="follow_hinge" type="revolute">
    <parent link="arm"/>
    <child link="finger_a"/>
    <origin xyz="0.4 0 0" rpy="0 0.5 0"/>
    <axis xyz="0 1 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
    <mimic joint="shoulder" multiplier="-1.5" offset="0.2"/>
  </joint>
  <joint name="follow_slider" type="prismatic">
    <parent link="arm"/>
    <child link="finger_b"/>
    <origin xyz="0.4 0.1 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
    <mimic joint="shoulder" multiplier="0.25"/>
  </joint>
  <joint name="follow_follower" type="continuous">
    <parent link="finger_a"/>
    <child link="finger_c"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <mimic joint="follow_hinge" multiplier="2" offset="-0.1"/>
  </joint>
</robot>
