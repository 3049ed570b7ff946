<?xml version="1.0"?>
<!-- A planar base (plane normal z, as pinocchio assumes) carrying a hinge. -->
<robot name="planar">
  <link name="world"/>
  <link name="cart"/>
  <link name="pole"/>
  <joint name="floor" type="planar">
    <parent link="world"/>
    <child link="cart"/>
    <origin xyz="0.1 0.2 0.05" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="hinge" type="revolute">
    <parent link="cart"/>
    <child link="pole"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
