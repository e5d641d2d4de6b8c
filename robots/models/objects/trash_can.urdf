<?xml version="1.0"?>
<!--
Trash can: open top, outer 0.30 x 0.30 x 0.40 m, walls and bottom 0.01 m thick. Frame on the
floor at the centre of the bottom.
-->
<robot name="trash_can">
  <material name="trash_can_color"><color rgba="0.55 0.57 0.62 1"/></material>
  <link name="trash_can">
    <visual><origin xyz="0 0 0.005" rpy="0 0 0"/><geometry><box size="0.3 0.3 0.01"/></geometry><material name="trash_can_color"/></visual>
    <visual><origin xyz="0.145 0 0.2" rpy="0 0 0"/><geometry><box size="0.01 0.3 0.4"/></geometry><material name="trash_can_color"/></visual>
    <visual><origin xyz="-0.145 0 0.2" rpy="0 0 0"/><geometry><box size="0.01 0.3 0.4"/></geometry><material name="trash_can_color"/></visual>
    <visual><origin xyz="0 0.145 0.2" rpy="0 0 0"/><geometry><box size="0.27999999999999997 0.01 0.4"/></geometry><material name="trash_can_color"/></visual>
    <visual><origin xyz="0 -0.145 0.2" rpy="0 0 0"/><geometry><box size="0.27999999999999997 0.01 0.4"/></geometry><material name="trash_can_color"/></visual>
    <collision><origin xyz="0 0 0.005" rpy="0 0 0"/><geometry><box size="0.3 0.3 0.01"/></geometry></collision>
    <collision><origin xyz="0.145 0 0.2" rpy="0 0 0"/><geometry><box size="0.01 0.3 0.4"/></geometry></collision>
    <collision><origin xyz="-0.145 0 0.2" rpy="0 0 0"/><geometry><box size="0.01 0.3 0.4"/></geometry></collision>
    <collision><origin xyz="0 0.145 0.2" rpy="0 0 0"/><geometry><box size="0.27999999999999997 0.01 0.4"/></geometry></collision>
    <collision><origin xyz="0 -0.145 0.2" rpy="0 0 0"/><geometry><box size="0.27999999999999997 0.01 0.4"/></geometry></collision>
  </link>
</robot>
