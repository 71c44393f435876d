<?xml version="1.0"?>
<!-- A small vehicle as descriptions are published: xacro with an argument, a macro file found
     by $(find pkg), a package:// mesh, Gazebo and ros2_control tags. Written for the uvms tests. -->
<robot name="test_vehicle" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="hull_mass" default="10.0"/>
  <xacro:include filename="$(find uvms_test_vehicle)/urdf/parts.xacro"/>
  <link name="base_link">
    <xacro:box_inertial m="$(arg hull_mass)" x="0.45" y="0.33" z="0.25"/>
    <visual><geometry><mesh filename="package://uvms_test_vehicle/meshes/hull.stl"/></geometry></visual>
    <collision><geometry><box size="0.45 0.33 0.25"/></geometry></collision>
  </link>
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/><child link="arm_mount"/>
    <origin xyz="0.2 0 0.12" rpy="0 0 0"/>
  </joint>
  <gazebo reference="base_link"><material>Gazebo/Blue</material></gazebo>
  <ros2_control name="thrusters" type="system"><hardware><plugin>none</plugin></hardware></ros2_control>
</robot>
