<?xml version="1.0"?>
<!--
Object 1: the 'T'-shaped object of the paper's Fig. 6, lying flat. Frame at the centre of the
bottom face of its bounding box; the cross bar runs along y at the front (+x), the stem along x.
Bar 0.05 x 0.20 x 0.04 m, stem 0.15 x 0.05 x 0.04 m.
-->
<robot name="object1">
  <material name="object1_color"><color rgba="0.85 0.25 0.2 1"/></material>
  <link name="object1">
    <visual><origin xyz="0.075 0 0.02" rpy="0 0 0"/><geometry><box size="0.05 0.2 0.04"/></geometry><material name="object1_color"/></visual>
    <visual><origin xyz="-0.025 0 0.02" rpy="0 0 0"/><geometry><box size="0.15 0.05 0.04"/></geometry><material name="object1_color"/></visual>
    <collision><origin xyz="0.075 0 0.02" rpy="0 0 0"/><geometry><box size="0.05 0.2 0.04"/></geometry></collision>
    <collision><origin xyz="-0.025 0 0.02" rpy="0 0 0"/><geometry><box size="0.15 0.05 0.04"/></geometry></collision>
  </link>
</robot>
