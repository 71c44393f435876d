<?xml version="1.0"?>
<!-- The structure of a Reach Bravo 7 description as generated from its xacro, for the uvms
     tests (written for uvms; lengths made up): a continuous joint on 0 0 -1, revolute joints,
     a prismatic push rod and two jaws driven by mimic joints of it (multipliers of both signs,
     offsets), and no inertial anywhere: a kinematic description. -->
<robot name="bravo_like">
  <link name="base_link"/>
  <link name="link_1"/>
  <joint name="axis_g" type="continuous">
    <parent link="base_link"/><child link="link_1"/><origin xyz="0.1 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/><limit effort="10" velocity="1"/>
  </joint>
  <link name="link_2"/>
  <joint name="axis_f" type="revolute">
    <parent link="link_1"/><child link="link_2"/><origin xyz="0.046 0 0.075" rpy="1.5708 0 0"/>
    <axis xyz="0 0 -1"/><limit lower="0" upper="3.2" effort="10" velocity="1"/>
  </joint>
  <link name="link_3"/>
  <joint name="axis_b" type="continuous">
    <parent link="link_2"/><child link="link_3"/><origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit effort="10" velocity="1"/>
  </joint>
  <link name="push_rod"/>
  <joint name="axis_a" type="prismatic">
    <parent link="link_3"/><child link="push_rod"/><origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.015" effort="10" velocity="1"/>
  </joint>
  <link name="jaw_outside"/>
  <joint name="jaw_outside_joint" type="revolute">
    <parent link="push_rod"/><child link="jaw_outside"/><origin xyz="0.02 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.5" effort="10" velocity="1"/>
    <mimic joint="axis_a" multiplier="30" offset="0.02"/>
  </joint>
  <link name="jaw_inside"/>
  <joint name="jaw_inside_joint" type="revolute">
    <parent link="push_rod"/><child link="jaw_inside"/><origin xyz="0.02 0 -0.02" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-0.5" upper="0" effort="10" velocity="1"/>
    <mimic joint="axis_a" multiplier="-30" offset="-0.02"/>
  </joint>
  <link name="tool_tip"/>
  <joint name="tool_joint" type="fixed">
    <parent link="push_rod"/><child link="tool_tip"/><origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
</robot>
