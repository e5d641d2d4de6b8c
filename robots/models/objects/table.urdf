<?xml version="1.0"?>
<!--
Table: top 0.80 x 1.20 x 0.04 m with its upper surface at z = 0.70 m, four legs. Frame on the
floor below the centre of the top.
-->
<robot name="table">
  <material name="table_color"><color rgba="0.65 0.5 0.35 1"/></material>
  <link name="table">
    <visual><origin xyz="0 0 0.68" rpy="0 0 0"/><geometry><box size="0.8 1.2 0.04"/></geometry><material name="table_color"/></visual>
    <visual><origin xyz="-0.36 -0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry><material name="table_color"/></visual>
    <visual><origin xyz="-0.36 0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry><material name="table_color"/></visual>
    <visual><origin xyz="0.36 -0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry><material name="table_color"/></visual>
    <visual><origin xyz="0.36 0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry><material name="table_color"/></visual>
    <collision><origin xyz="0 0 0.68" rpy="0 0 0"/><geometry><box size="0.8 1.2 0.04"/></geometry></collision>
    <collision><origin xyz="-0.36 -0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry></collision>
    <collision><origin xyz="-0.36 0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry></collision>
    <collision><origin xyz="0.36 -0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry></collision>
    <collision><origin xyz="0.36 0.56 0.33" rpy="0 0 0"/><geometry><box size="0.04 0.04 0.66"/></geometry></collision>
  </link>
</robot>
