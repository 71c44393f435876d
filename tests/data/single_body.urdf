<?xml version="1.0"?>
<!-- Test fixture: a lone vehicle (no arm), for analytic single-body checks.
     Centre of gravity at the body origin so surge, heave and roll decouple exactly. -->
<robot name="single_body">
  <link name="vehicle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="50.0"/>
      <inertia ixx="2.0" ixy="0" ixz="0" iyy="8.0" iyz="0" izz="8.0"/>
    </inertial>
  </link>
  <joint name="end_effector_joint" type="fixed">
    <parent link="vehicle"/>
    <child link="end_effector"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
</robot>
