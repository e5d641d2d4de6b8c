<?xml version="1.0"?>
<!--
Obstacle: box 0.12 x 0.12 x 0.2 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_box_large">
  <material name="obstacle_box_large_color"><color rgba="0.6 0.6 0.2 1"/></material>
  <link name="obstacle_box_large">
    <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.12 0.12 0.2"/></geometry><material name="obstacle_box_large_color"/></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.12 0.12 0.2"/></geometry></collision>
  </link>
</robot>
