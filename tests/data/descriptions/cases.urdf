<?xml version="1.0"?>
<!-- Joints as descriptions publish them, for the uvms tests (written for uvms): a continuous
     joint on a negative axis, a revolute joint on an oblique axis, a joint with lower == upper,
     a prismatic push rod driving two massless jaws by a chain of mimic joints (jaw2 mimics jaw1,
     which mimics the push rod), and Gazebo / transmission tags. -->
<robot name="cases">
  <link name="vehicle">
    <inertial><origin xyz="0.01 0 0.02" rpy="0 0 0"/><mass value="11.0"/>
      <inertia ixx="0.2" ixy="0.01" ixz="0" iyy="0.4" iyz="0" izz="0.45"/></inertial>
  </link>
  <link name="mount"/>
  <joint name="mount_joint" type="fixed">
    <parent link="vehicle"/><child link="mount"/><origin xyz="0.25 0 0.1" rpy="0 0 0.2"/>
  </joint>
  <link name="turret">
    <inertial><origin xyz="0 0 0.03" rpy="0 0 0"/><mass value="0.9"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="turn" type="continuous">
    <parent link="mount"/><child link="turret"/><origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <link name="boom">
    <inertial><origin xyz="0.12 0 0" rpy="0 0 0"/><mass value="1.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="lift" type="revolute">
    <parent link="turret"/><child link="boom"/><origin xyz="0 0 0.06" rpy="0.3 0 0"/>
    <axis xyz="0.3 -0.5 0.8"/><limit lower="-1.5" upper="1.5" effort="30" velocity="1.0"/>
  </joint>
  <link name="wrist">
    <inertial><origin xyz="0.03 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
  </link>
  <joint name="fold" type="revolute">
    <parent link="boom"/><child link="wrist"/><origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="0.4" upper="0.4" effort="0" velocity="0"/>
  </joint>
  <link name="rod">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="push_rod" type="prismatic">
    <parent link="wrist"/><child link="rod"/><origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.02" effort="40" velocity="0.05"/>
  </joint>
  <link name="jaw1"/>
  <joint name="jaw1_joint" type="revolute">
    <parent link="rod"/><child link="jaw1"/><origin xyz="0.04 0.015 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.6" effort="10" velocity="1"/>
    <mimic joint="push_rod" multiplier="20" offset="0.1"/>
  </joint>
  <link name="jaw2"/>
  <joint name="jaw2_joint" type="revolute">
    <parent link="rod"/><child link="jaw2"/><origin xyz="0.04 -0.015 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-0.6" upper="0" effort="10" velocity="1"/>
    <mimic joint="jaw1_joint" multiplier="-1" offset="0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="rod"/><child link="tool"/><origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <transmission name="push_rod_trans"><type>transmission_interface/SimpleTransmission</type>
    <joint name="push_rod"><hardwareInterface>EffortJointInterface</hardwareInterface></joint></transmission>
  <gazebo reference="rod"><mu1>1.0</mu1></gazebo>
</robot>
