<?xml version="1.0"?>
<!-- A small three-axis robot written for fricobs (no download needed): a pan joint about the vertical axis,
     a tilt joint about a horizontal axis, a prismatic slide along the tilted arm, and a fixed tool. -->
<robot name="pan_tilt_slide">
  <link name="base">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="turret">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.8"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0009"/></inertial>
  </link>
  <link name="boom">
    <inertial><origin xyz="0.12 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0026"/></inertial>
  </link>
  <link name="carriage">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0.03 0 0"/><mass value="0.1"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00004" iyz="0" izz="0.00004"/></inertial>
  </link>
  <joint name="pan" type="revolute">
    <parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="5"/>
  </joint>
  <joint name="tilt" type="revolute">
    <parent link="turret"/><child link="boom"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="5"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="boom"/><child link="carriage"/>
    <origin xyz="0.10 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.15" effort="50" velocity="0.5"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="carriage"/><child link="tool"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
  </joint>
</robot>
