<?xml version="1.0"?>
<!-- A vehicle with a Reach-Bravo-like arm and gripper, for the uvms tests (written for uvms; the
     values are made up, of the right order): a continuous joint on 0 0 -1, a revolute joint, a
     prismatic push rod that drives two jaws by mimic joints (jaw1 = 25 rod + 0.05, jaw2 mimics
     jaw1: -1 jaw1 + 0.02, a chain) and a prismatic pad on jaw1 that mimics the rod with a
     negative multiplier (a follower carried by another follower of the same leader). Every link
     has an inertial: the dynamics case. jaw1's upper limit (0.4 rad) bounds the rod to 14 mm. -->
<robot name="mimic_gripper">
  <link name="vehicle">
    <inertial><origin xyz="0.01 0 0.02" rpy="0 0 0"/><mass value="11.0"/>
      <inertia ixx="0.2" ixy="0.01" ixz="0" iyy="0.4" iyz="0" izz="0.45"/></inertial>
  </link>
  <link name="base_link"/>
  <joint name="mount" type="fixed">
    <parent link="vehicle"/><child link="base_link"/><origin xyz="0.25 0 0.1" rpy="0 0 0.2"/>
  </joint>
  <link name="e_link">
    <inertial><origin xyz="0 0 0.03" rpy="0 0 0"/><mass value="0.9"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="axis_e" type="continuous">
    <parent link="base_link"/><child link="e_link"/><origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/><limit effort="10" velocity="1"/>
  </joint>
  <link name="d_link">
    <inertial><origin xyz="0.12 0 0" rpy="0 0 0"/><mass value="1.1"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="axis_d" type="revolute">
    <parent link="e_link"/><child link="d_link"/><origin xyz="0 0 0.06" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="30" velocity="1.0"/>
  </joint>
  <link name="rod">
    <inertial><origin xyz="0.02 0 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="push_rod" type="prismatic">
    <parent link="d_link"/><child link="rod"/><origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.015" effort="40" velocity="0.05"/>
  </joint>
  <link name="jaw1">
    <inertial><origin xyz="0.03 0.005 0" rpy="0 0 0"/><mass value="0.08"/>
      <inertia ixx="0.00001" ixy="0.000002" ixz="0" iyy="0.00003" iyz="0" izz="0.00003"/></inertial>
  </link>
  <joint name="jaw1_joint" type="revolute">
    <parent link="rod"/><child link="jaw1"/><origin xyz="0.04 0.015 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.4" effort="10" velocity="2"/>
    <mimic joint="push_rod" multiplier="25" offset="0.05"/>
  </joint>
  <link name="jaw2">
    <inertial><origin xyz="0.03 -0.005 0.001" rpy="0 0 0"/><mass value="0.07"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.00003"/></inertial>
  </link>
  <joint name="jaw2_joint" type="revolute">
    <parent link="rod"/><child link="jaw2"/><origin xyz="0.04 -0.015 0" rpy="0 0 0"/>
    <axis xyz="0 0.2 1"/><limit lower="-0.6" upper="0" effort="10" velocity="2"/>
    <mimic joint="jaw1_joint" multiplier="-1" offset="0.02"/>
  </joint>
  <link name="pad">
    <inertial><origin xyz="0.005 0 0" rpy="0 0 0"/><mass value="0.02"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/></inertial>
  </link>
  <joint name="pad_joint" type="prismatic">
    <parent link="jaw1"/><child link="pad"/><origin xyz="0.05 0 0" rpy="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-0.01" upper="0.01" effort="5" velocity="0.1"/>
    <mimic joint="push_rod" multiplier="-0.4" offset="0.001"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="rod"/><child link="tool"/><origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
