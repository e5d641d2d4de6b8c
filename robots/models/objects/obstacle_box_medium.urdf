<?xml version="1.0"?>
<!--
Obstacle: box 0.08 x 0.08 x 0.12 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_box_medium">
  <material name="obstacle_box_medium_color"><color rgba="0.6 0.6 0.2 1"/></material>
  <link name="obstacle_box_medium">
    <visual><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><box size="0.08 0.08 0.12"/></geometry><material name="obstacle_box_medium_color"/></visual>
    <collision><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><box size="0.08 0.08 0.12"/></geometry></collision>
  </link>
</robot>
