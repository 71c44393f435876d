# The xacro test vehicle carrying the published Oberon 7 arm (UUV Simulator, Apache-2.0),
# mounted under its arm_mount link with the prefix arm_. Written for the uvms tests; the
# Oberon meshes are given by the tests through a package folder (package_paths below is
# relative to this file, and the tests add theirs).
name: vehicle-oberon
urdf: pkgs/uvms_test_vehicle/urdf/vehicle.urdf.xacro
package_paths: [pkgs]
xacro_args: {hull_mass: "14.5"}
attach:
  - {urdf: ../oberon7/model.urdf, parent: arm_mount, xyz: [0.05, 0.0, 0.02], rpy: [3.14159265358979, 0.0, 0.0], prefix: arm_}
locked_joints: {arm_/finger_left_joint: 0.2, arm_/finger_right_joint: 0.2}
end_effector_frame: arm_/end_effector
environment:
  gravity: {value: 9.81, source: "test fixture"}
  water_density: {value: 1000.0, source: "test fixture"}
  current_W: {value: [0.0, 0.0, 0.0], source: "test fixture"}
links: {}
actuation:
  vehicle_force_limits: {value: [100.0, 100.0, 100.0, 10.0, 50.0, 50.0], source: "test fixture"}
  joint_friction: {value: {}, source: "test fixture"}
  joint_stop_stiffness: {value: 2000.0, source: "test fixture"}
  joint_stop_damping: {value: 20.0, source: "test fixture"}
  speed_governor_time_constant: {value: 0.005, source: "test fixture"}
