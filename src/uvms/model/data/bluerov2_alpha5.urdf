<?xml version="1.0"?>
<!--
  uvms model "bluerov2-alpha5": the Hinsdale 2023 pool rig, a BlueROV2 Heavy with ballast and
  foam carrying a Reach Alpha 5 arm. Rigid-body tree only; water, ballast and actuation are in
  bluerov2_alpha5.yaml.

  Derived from blue_rov_hardware_fixedjaw.urdf of hkolano/UVMS-SysID-with-EAs (folder
  data/hinsdale-data-2023/source-model), MIT licence, Copyright (c) 2023 Hannah Kolano;
  the licence text is in LICENSE-hinsdale beside this file. Changes (docs/validation.md):

  * Frames. The source is ROS/REP-103 FLU (z up: its centre of buoyancy 2 cm above the
    centre of gravity, its bottom weights at z < 0). uvms bodies are FRD, so the vehicle frame
    is the source's turned by pi about x: every vehicle-frame vector (x, y, z) becomes
    (x, -y, -z). The arm mount joint carries that rotation (rpy = pi 0 0), so every arm link
    frame is exactly the source's.
  * Joint zeros. The source's offsets (MainPitchValidation.jl: base yaw = axis_e - 3.07 rad,
    wrist = axis_b - 2.879 rad) are built into the origins of r5m_joint5 and r5m_joint2
    (origin R_new = R_src Rz(-offset)), so the joint angle is the arm's raw reading and the
    source's limits [0, 6.2] / [0, 6.0] rad are the readings' range. Link frames are unchanged.
  * Masses. The source folds a scalar added mass into each mass ("actual + added"). Here:
    actual masses (the source's comments; data README): vehicle 13.17 kg (the source's
    vehicle weight; with the ballast and foam of the YAML the vehicle weighs the measured
    14.24 kg), base 0.341, shoulder 0.194, upper arm 0.429, elbow 0.115, wrist 0.333, jaw
    0.05 kg (0.025 per jaw). Each arm inertia is the source's scaled by actual/source mass
    (the mass distribution kept). The vehicle's total inertia is the source's
    (0.228, 0.381, 0.4185) scaled by 14.24/25.14 = (0.12915, 0.21581, 0.23705) kg m^2; the
    link below carries that minus the parallel-axis share of the YAML's ballast point masses.
    The vehicle's centre of gravity is at its origin, where the source's restoring model puts
    its weight (MagicNumBlueROVHardware.jl); the source URDF's inertial origin z = -0.02 m is
    not used by the source's restoring terms.
  * Velocity limits: the trials' 30 deg/s (joints 5, 4, 3) and 50 deg/s (joint 2)
    (docs/sources.md, Reach Alpha 5). Visual meshes are not shipped; collision cylinders kept
    (r = 0.02 m: the strip-theory added mass of the YAML uses them).
-->
<robot name="bluerov2_alpha5">
  <link name="vehicle_frame">
    <!-- the frame's envelope for whole-body contact: 457 x 338 x 254 mm (Blue Robotics, BlueROV2
         technical details), centred on the vehicle frame's origin (an estimate: the source model
         gives no envelope); the Heavy's vertical thrusters' guards beyond its sides are not in it -->
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.457 0.338 0.254"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.17"/>
      <inertia ixx="0.1016552" ixy="0.01335264" ixz="-0.01235933" iyy="0.1829581" iyz="-0.00507652" izz="0.1956972"/>
    </inertial>
  </link>

  <!-- fixed links of the source, kept as frames (no mass) -->
  <link name="vehicle_ballast"/>
  <joint name="frame_to_ballast" type="fixed">
    <parent link="vehicle_frame"/>
    <child link="vehicle_ballast"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="vehicle_cans"/>
  <joint name="frame_to_cans" type="fixed">
    <parent link="vehicle_frame"/>
    <child link="vehicle_cans"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- source: xyz .25 -.10965 0.005 in FLU -->
  <joint name="arm_to_vehicle" type="fixed">
    <parent link="vehicle_frame"/>
    <child link="r5m_base_link"/>
    <origin xyz="0.25 0.10965 -0.005" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="r5m_base_link">
    <collision>
      <origin xyz="-0.075 0 0" rpy="0 1.57075 0"/>
      <geometry><cylinder length="0.150" radius="0.020"/></geometry>
    </collision>
    <inertial>
      <!-- actual 0.341 kg (source 0.53 actual + added); inertia x 0.341/0.53 -->
      <origin xyz="-0.075 -0.006 -0.003" rpy="0 0 0"/>
      <mass value="0.341"/>
      <inertia ixx="6.36962e-05" ixy="8.94321e-05" ixz="7.39906e-05" iyy="0.00278848" iyz="1.93019e-06" izz="0.00279749"/>
    </inertial>
  </link>

  <!-- base yaw: joint angle = axis_e (source: axis_e - 3.07 with origin rpy 0 0 0) -->
  <joint name="r5m_joint5" type="revolute">
    <parent link="r5m_base_link"/>
    <child link="r5m_shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 -3.07"/>
    <axis xyz="0 0 1"/>
    <limit effort="9.0" lower="0.0" upper="6.2" velocity="0.5236"/>
  </joint>

  <link name="r5m_shoulder_link">
    <collision>
      <origin xyz="0 0 0.010" rpy="0 0 0"/>
      <geometry><cylinder length="0.066" radius="0.020"/></geometry>
    </collision>
    <inertial>
      <!-- actual 0.194 kg (source 0.226); inertia x 0.194/0.226 -->
      <origin xyz="0.005 -0.001 0.016" rpy="0 0 0"/>
      <mass value="0.194"/>
      <inertia ixx="0.000168248" ixy="4.29204e-06" ixz="4.6354e-05" iyy="0.00018885" iyz="2.57522e-06" izz="5.75133e-05"/>
    </inertial>
  </link>

  <!-- shoulder: joint angle = axis_d -->
  <joint name="r5m_joint4" type="revolute">
    <parent link="r5m_shoulder_link"/>
    <child link="r5m_upper_arm_link"/>
    <origin xyz="0.020 0 0.046" rpy="1.57075 1.3 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="9.0" lower="0.0" upper="3.5" velocity="0.5236"/>
  </joint>

  <link name="r5m_upper_arm_link">
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.57075 -0.27075"/>
      <geometry><cylinder length="0.145" radius="0.020"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder length="0.040" radius="0.020"/></geometry>
    </collision>
    <inertial>
      <!-- actual 0.429 kg (source 0.630); inertia x 0.429/0.630 -->
      <origin xyz="0.073 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.429"/>
      <inertia ixx="5.92429e-05" ixy="-5.17524e-05" ixz="-6.80952e-06" iyy="0.00334075" iyz="0" izz="0.00335641"/>
    </inertial>
  </link>

  <!-- elbow: joint angle = axis_c -->
  <joint name="r5m_joint3" type="revolute">
    <parent link="r5m_upper_arm_link"/>
    <child link="r5m_forearm_link"/>
    <origin xyz="0.15 0 0" rpy="3.1415 0 1.3"/>
    <axis xyz="0 0 1"/>
    <limit effort="9.0" lower="0.0" upper="3.5" velocity="0.5236"/>
  </joint>

  <link name="r5m_forearm_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder length="0.040" radius="0.020"/></geometry>
    </collision>
    <inertial>
      <!-- actual 0.115 kg (source 0.147); inertia x 0.115/0.147 -->
      <origin xyz="0.017 -0.026 -0.002" rpy="0 0 0"/>
      <mass value="0.115"/>
      <inertia ixx="9.93537e-05" ixy="-4.77211e-05" ixz="-7.82313e-07" iyy="4.85034e-05" iyz="0" izz="0.000127517"/>
    </inertial>
  </link>

  <!-- wrist roll: joint angle = axis_b (source: axis_b - 2.879 with origin rpy -1.57075 0 0;
       here rpy of Rx(-1.57075) Rz(-2.879)) -->
  <joint name="r5m_joint2" type="revolute">
    <parent link="r5m_forearm_link"/>
    <child link="r5m_wrist_link"/>
    <origin xyz="0.020 0 0" rpy="1.5707483555560127 -0.2625926533013483 -3.1415802009661813"/>
    <axis xyz="0 0 1"/>
    <limit effort="5.0" lower="0.0" upper="6.0" velocity="0.8727"/>
  </joint>

  <link name="r5m_wrist_link">
    <collision>
      <origin xyz="0 0 -0.070" rpy="0 0 0"/>
      <geometry><cylinder length="0.140" radius="0.020"/></geometry>
    </collision>
    <inertial>
      <!-- actual 0.333 kg (source 0.559); inertia x 0.333/0.559 -->
      <origin xyz="0.0 0.003 -0.098" rpy="0 0 0"/>
      <mass value="0.333"/>
      <inertia ixx="0.00366479" ixy="-1.19141e-06" ixz="-2.38283e-06" iyy="0.00367968" iyz="0" izz="4.70608e-05"/>
    </inertial>
  </link>

  <!-- the jaw: held as recorded (fixed; axis_a barely moves in the trials). r5m_jaw is the
       end-effector frame (source: a 0.01 kg placeholder, not a real part: massless here) -->
  <link name="r5m_jaw"/>
  <joint name="r5m_joint_jaw" type="fixed">
    <parent link="r5m_wrist_link"/>
    <child link="r5m_jaw"/>
    <origin xyz="0 0 -0.190" rpy="0 0 0"/>
  </joint>

  <link name="r5m_jaw1">
    <collision>
      <origin xyz="-0.01 -0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.09 0.01"/></geometry>
    </collision>
    <inertial>
      <!-- jaw 0.05 kg actual (README) split over the two jaws; source 0.05 each, inertia x 0.5 -->
      <origin xyz="-0.01 -0.045 0.0" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/>
    </inertial>
  </link>
  <link name="r5m_jaw2">
    <collision>
      <origin xyz="0.01 -0.045 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.09 0.01"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.01 -0.045 0.0" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="5e-06" ixy="0" ixz="0" iyy="5e-06" iyz="0" izz="5e-06"/>
    </inertial>
  </link>
  <joint name="r5m_joint1_1" type="fixed">
    <parent link="r5m_jaw"/>
    <child link="r5m_jaw2"/>
    <origin xyz="-0.015 0 .05" rpy="1.57075 0 0"/>
  </joint>
  <joint name="r5m_joint1_2" type="fixed">
    <parent link="r5m_jaw"/>
    <child link="r5m_jaw1"/>
    <origin xyz="0.015 0 .05" rpy="1.57075 0 0"/>
  </joint>
</robot>
