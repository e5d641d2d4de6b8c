<?xml version="1.0"?>
<!--
Object 2: a mug (body cylinder radius 0.035 m, height 0.10 m, with a handle on +x). Both end
faces are flat, so it can stand upright or upside down. Frame at the centre of the bottom face.
-->
<robot name="object2">
  <material name="object2_color"><color rgba="0.2 0.55 0.85 1"/></material>
  <link name="object2">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.1"/></geometry><material name="object2_color"/></visual>
    <visual><origin xyz="0.045 0 0.05" rpy="0 0 0"/><geometry><box size="0.03 0.015 0.06"/></geometry><material name="object2_color"/></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.1"/></geometry></collision>
    <collision><origin xyz="0.045 0 0.05" rpy="0 0 0"/><geometry><box size="0.03 0.015 0.06"/></geometry></collision>
  </link>
</robot>
