<?xml version="1.0"?>
<!-- uvms model "nessie-hdt": Nessie VII AUV carrying an HDT-MK3-M-like 6R arm.
     Frames: vehicle body frame FRD (x forward, y starboard, z down), origin at the centre of buoyancy.
     Vehicle: mass 60 kg (paper, Sec. 4; lab vehicle_model.yaml), CoG (-0.008, 0, 0.02) m (lab model),
     inertia of a solid cylinder r = 0.15 m, L = 1.7 m (lab model formulas: Ix = m r^2/2, Iy = Iz = m(3r^2+L^2)/12).
     Arm: no public parameter set exists; every arm value here is an estimate (see docs/model.md):
     shoulder yaw and pitch axes meet at the arm base; link lengths 0.35 + 0.30 + 0.08 + 0.04 + 0.03 m add up to the paper's 0.8 m extended length, masses to the paper's 9 kg,
     inertias are solid cylinders of the paper's link radius 0.07 m about the link centre,
     joint limits are typical of a 6R underwater arm, 0.75 rad/s speed limit per joint (paper, Sec. 4).
     Hydrodynamic parameters are not in URDF; they are in nessie_hdt.yaml beside this file.
     Collision shapes (whole-body contact, docs/contact.md): the vehicle as the lab model's cylinder
     (r = 0.15 m, L = 1.7 m, about the centre of buoyancy); each arm link from its joint to the next
     as a cylinder of the paper's link radius 0.07 m. The tool (link6, 3 cm to the tool point) has
     none: the end-effector point is its contact, so the wrist's cap ends 3 cm behind that point. -->
<robot name="nessie_hdt">
  <link name="vehicle">
    <inertial>
      <origin xyz="-0.008 0 0.02" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="0.675000" ixy="0" ixz="0" iyy="14.787500" iyz="0" izz="14.787500"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="1.7" radius="0.15"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="vehicle"/>
    <child link="link1"/>
    <origin xyz="0.45 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.00351667" ixy="0" ixz="0" iyy="0.00351667" iyz="0" izz="0.00490000"/>
    </inertial>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.3" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="2.6"/>
      <inertia ixx="0.00637000" ixy="0" ixz="0" iyy="0.02972667" iyz="0" izz="0.02972667"/>
    </inertial>
    <collision>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.35" radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="elbow_pitch" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="2.2" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.00539000" ixy="0" ixz="0" iyy="0.01919500" iyz="0" izz="0.01919500"/>
    </inertial>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.3" radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00245000" ixy="0" ixz="0" iyy="0.00175833" iyz="0" izz="0.00175833"/>
    </inertial>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.08" radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.00171500" ixy="0" ixz="0" iyy="0.00095083" iyz="0" izz="0.00095083"/>
    </inertial>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.04" radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="tool_roll" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="0.75"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00122500" ixy="0" ixz="0" iyy="0.00065000" iyz="0" izz="0.00065000"/>
    </inertial>
  </link>
  <joint name="end_effector_joint" type="fixed">
    <parent link="link6"/>
    <child link="end_effector"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
</robot>
