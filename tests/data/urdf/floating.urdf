<?xml version="1.0"?>
<!-- A free-floating body below a fixed mount, with a hinge on it. -->
<robot name="floating">
  <link name="ground"/>
  <link name="mount"/>
  <link name="body"/>
  <link name="leg"/>
  <joint name="mount_joint" type="fixed">
    <parent link="ground"/>
    <child link="mount"/>
    <origin xyz="0 0 1" rpy="0 0.3 0"/>
  </joint>
  <joint name="free" type="floating">
    <parent link="mount"/>
    <child link="body"/>
    <origin xyz="0.1 0 0" rpy="0.2 0 0"/>
  </joint>
  <joint name="hip" type="revolute">
    <parent link="body"/>
    <child link="leg"/>
    <origin xyz="0 0.2 -0.1"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
