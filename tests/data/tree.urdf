<?xml version="1.0"?>
<!-- Test tree for uvms: a vehicle with a fixed camera, a fixed arm mount, a revolute joint with
     an unaligned negative axis, a prismatic joint on an oblique axis, a continuous wrist, a fixed
     tool link, and a gripper of two revolute jaws (a branch). Written for the uvms tests. -->
<robot name="tree">
  <link name="vehicle">
    <inertial><origin xyz="0.02 -0.01 0.03" rpy="0 0 0"/><mass value="12.0"/>
      <inertia ixx="0.30" ixy="0.01" ixz="-0.02" iyy="0.55" iyz="0.005" izz="0.62"/></inertial>
  </link>
  <link name="camera">
    <inertial><origin xyz="0.01 0 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0011"/></inertial>
  </link>
  <joint name="camera_mount" type="fixed">
    <parent link="vehicle"/><child link="camera"/><origin xyz="0.3 0 -0.05" rpy="0 0.2 0"/>
  </joint>
  <link name="arm_mount">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="vehicle"/><child link="arm_mount"/><origin xyz="0.25 -0.1 0.1" rpy="3.14159265358979 0 0.3"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.1 0 0.01" rpy="0 0.1 0"/><mass value="0.8"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.0045"/></inertial>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="arm_mount"/><child link="upper"/><origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/><limit lower="-2.5" upper="2.5" effort="20" velocity="1.5"/>
  </joint>
  <link name="slider">
    <inertial><origin xyz="0.05 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0015"/></inertial>
  </link>
  <joint name="extend" type="prismatic">
    <parent link="upper"/><child link="slider"/><origin xyz="0.2 0 0" rpy="0 0 0.1"/>
    <axis xyz="0.8 0.6 0"/><limit lower="-0.05" upper="0.15" effort="50" velocity="0.2"/>
  </joint>
  <link name="wrist">
    <inertial><origin xyz="0.03 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/></inertial>
  </link>
  <joint name="roll" type="continuous">
    <parent link="slider"/><child link="wrist"/><origin xyz="0.1 0 0" rpy="0.2 0 0"/>
    <axis xyz="1 0 0"/><limit effort="5" velocity="2.0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_mount" type="fixed">
    <parent link="wrist"/><child link="tool"/><origin xyz="0.12 0 0" rpy="0 0 0"/>
  </joint>
  <link name="jaw_left">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/></inertial>
  </link>
  <joint name="jaw_left_joint" type="revolute">
    <parent link="wrist"/><child link="jaw_left"/><origin xyz="0.08 0.02 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.6" effort="2" velocity="1"/>
  </joint>
  <link name="jaw_right">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/></inertial>
  </link>
  <joint name="jaw_right_joint" type="revolute">
    <parent link="wrist"/><child link="jaw_right"/><origin xyz="0.08 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/><limit lower="0" upper="0.6" effort="2" velocity="1"/>
  </joint>
</robot>
