<?xml version="1.0"?>
<!--
Obstacle: cylinder radius 0.03 m, height 0.15 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_cylinder_medium">
  <material name="obstacle_cylinder_medium_color"><color rgba="0.55 0.45 0.65 1"/></material>
  <link name="obstacle_cylinder_medium">
    <visual><origin xyz="0 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.15"/></geometry><material name="obstacle_cylinder_medium_color"/></visual>
    <collision><origin xyz="0 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.15"/></geometry></collision>
  </link>
</robot>
