# cases.urdf with its gripper held closed: the push rod locked at 1 cm locks the two jaws that
# mimic it (jaw1 at 20 x 0.01 + 0.1 = 0.3 rad, jaw2 at -0.3 rad). Written for the uvms tests.
name: cases
urdf: cases.urdf
locked_joints: {push_rod: 0.01}
end_effector_frame: tool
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
