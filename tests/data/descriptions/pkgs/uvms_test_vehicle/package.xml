<?xml version="1.0"?>
<!-- A ROS package layout for the uvms tests (xacro, package:// and $(find) without ROS). Written for uvms. -->
<package format="2">
  <name>uvms_test_vehicle</name>
  <version>0.0.0</version>
  <description>Test vehicle description for uvms</description>
  <maintainer email="none@example.com">uvms</maintainer>
  <license>same as uvms</license>
</package>
