<?xml version="1.0"?>
<!-- Test fixture for `uvms animate`: a small made-up rig whose links carry URDF visual geometry of
     every kind (box, cylinder, sphere, an OBJ mesh, a visual on the fixed end-effector link), with
     joint names unlike nessie-hdt's. All numbers are made up. -->
<robot name="animate_rig">
  <material name="orange"><color rgba="1.0 0.5 0.1 1.0"/></material>
  <link name="hull">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.3" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.1"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.8 0.4 0.25"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <joint name="turret" type="revolute">
    <parent link="hull"/>
    <child link="upper"/>
    <origin xyz="0.3 0 0.125" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="20.0" velocity="1.0"/>
  </joint>
  <link name="upper">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
      <material name="grey"><color rgba="0.6 0.6 0.65 1.0"/></material>
    </visual>
  </link>
  <joint name="knuckle" type="revolute">
    <parent link="upper"/>
    <child link="fore"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="20.0" velocity="1.0"/>
  </joint>
  <link name="fore">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="wedge.obj" scale="0.2 0.1 0.1"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 1.0 1.0"/></material>
    </visual>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="fore"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <visual>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.06 0.06"/></geometry>
      <material name="green"><color rgba="0.1 0.9 0.3 1.0"/></material>
    </visual>
  </link>
</robot>
