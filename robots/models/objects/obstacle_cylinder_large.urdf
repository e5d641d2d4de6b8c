<?xml version="1.0"?>
<!--
Obstacle: cylinder radius 0.05 m, height 0.25 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_cylinder_large">
  <material name="obstacle_cylinder_large_color"><color rgba="0.55 0.45 0.65 1"/></material>
  <link name="obstacle_cylinder_large">
    <visual><origin xyz="0 0 0.125" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.25"/></geometry><material name="obstacle_cylinder_large_color"/></visual>
    <collision><origin xyz="0 0 0.125" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.25"/></geometry></collision>
  </link>
</robot>
