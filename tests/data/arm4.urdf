<?xml version="1.0"?>
<!-- Test model for uvms (issue 7/8: any joint count): Nessie VII's vehicle (the same inertial as
     src/uvms/model/data/nessie_hdt.urdf) carrying a 4-joint revolute arm, yaw + three pitch joints,
     link lengths 0.35 + 0.30 + 0.15 m (0.8 m extended), 7 kg. Values are plausible, not a real arm. -->
<robot name="arm4_test">
  <link name="vehicle">
    <inertial>
      <origin xyz="-0.008 0 0.02" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="0.675000" ixy="0" ixz="0" iyy="14.787500" iyz="0" izz="14.787500"/>
    </inertial>
  </link>
  <joint name="base_yaw" type="revolute">
    <parent link="vehicle"/>
    <child link="a1"/>
    <origin xyz="0.45 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="a1">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0035" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0049"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="a1"/>
    <child link="a2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.3" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="a2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="2.6"/>
      <inertia ixx="0.0064" ixy="0" ixz="0" iyy="0.0297" iyz="0" izz="0.0297"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="a2"/>
    <child link="a3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="2.2" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="a3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0044" ixy="0" ixz="0" iyy="0.0157" iyz="0" izz="0.0157"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="a3"/>
    <child link="a4"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="a4">
    <inertial>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.0017" iyz="0" izz="0.0017"/>
    </inertial>
  </link>
  <joint name="end_effector_joint" type="fixed">
    <parent link="a4"/>
    <child link="end_effector"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
</robot>
