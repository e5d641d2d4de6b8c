<?xml version="1.0"?>
<!--
Object 3: a dumbbell lying on the table, axis along y: two discs (radius 0.03 m, 0.04 m thick)
joined by a bar (radius 0.012 m). Overall length 0.20 m. Frame below the centre, on the table.
-->
<robot name="object3">
  <material name="object3_color"><color rgba="0.3 0.7 0.3 1"/></material>
  <link name="object3">
    <visual><origin xyz="0 0.08 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry><material name="object3_color"/></visual>
    <visual><origin xyz="0 -0.08 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry><material name="object3_color"/></visual>
    <visual><origin xyz="0 0 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.012" length="0.12"/></geometry><material name="object3_color"/></visual>
    <collision><origin xyz="0 0.08 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 -0.08 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 0.03" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.012" length="0.12"/></geometry></collision>
  </link>
</robot>
