<?xml version="1.0"?>
<!-- The root link "torso" comes last, and joints are listed before their parents' joint.
     Axes default to x, origins to the identity. -->
<robot name="root_last">
  <link name="hand"/>
  <link name="upper_arm"/>
  <joint name="wrist" type="continuous">
    <parent link="upper_arm"/>
    <child link="hand"/>
    <origin xyz="0 0 0.3"/>
  </joint>
  <joint name="head_nod" type="revolute">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.5" rpy="0 0 1.0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
  <link name="head"/>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/>
    <child link="upper_arm"/>
    <origin xyz="0.2 0 0.4" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <link name="torso"/>
</robot>
