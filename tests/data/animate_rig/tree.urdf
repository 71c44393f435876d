<?xml version="1.0"?>
<!-- Test fixture for `uvms animate`: a made-up tree (a branch at the body) with a continuous,
     a prismatic and a revolute joint and a fixed link, loaded as a bare (dry) URDF model. -->
<robot name="animate_tree">
  <link name="base">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="10.0"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/></inertial>
  </link>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="rotor"/>
    <origin xyz="0.3 0.1 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit effort="5.0" velocity="3.0"/>
  </joint>
  <link name="rotor">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0 -0.1 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.3" effort="50.0" velocity="0.2"/>
  </joint>
  <link name="carriage">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="carriage"/><child link="hand"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="5.0" velocity="1.0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="tip_mount" type="fixed">
    <parent link="hand"/><child link="tip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
