<?xml version="1.0"?>
<!--
Obstacle: box 0.05 x 0.05 x 0.05 m, frame at the centre of the bottom face.
-->
<robot name="obstacle_box_small">
  <material name="obstacle_box_small_color"><color rgba="0.6 0.6 0.2 1"/></material>
  <link name="obstacle_box_small">
    <visual><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry><material name="obstacle_box_small_color"/></visual>
    <collision><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision>
  </link>
</robot>
