<?xml version="1.0"?>
<!--
Obstacle: cylinder radius 0.02 m, height 0.08 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_cylinder_small">
  <material name="obstacle_cylinder_small_color"><color rgba="0.55 0.45 0.65 1"/></material>
  <link name="obstacle_cylinder_small">
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.08"/></geometry><material name="obstacle_cylinder_small_color"/></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.02" length="0.08"/></geometry></collision>
  </link>
</robot>
