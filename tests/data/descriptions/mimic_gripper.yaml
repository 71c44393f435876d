# mimic_gripper.urdf in water, written for the uvms tests (values of the right order, made up):
# friction on the push rod and on jaw1 (a follower: it acts on the rod as 25^2 x its value),
# hydrodynamics on the vehicle and on jaw1.
name: mimic-gripper
urdf: mimic_gripper.urdf
end_effector_frame: tool
environment:
  gravity: {value: 9.81, source: "test fixture"}
  water_density: {value: 1000.0, source: "test fixture"}
  current_W: {value: [0.0, 0.0, 0.0], source: "test fixture"}
links:
  vehicle:
    volume: {value: 0.0108, source: "test fixture"}
    center_of_buoyancy: {value: [0.0, 0.0, -0.01], source: "test fixture"}
    hydro_frame: {value: {xyz: [0, 0, 0], rpy: [0, 0, 0]}, source: "test fixture"}
    added_mass: {value: [5.0, 12.0, 14.0, 0.1, 0.15, 0.2], source: "test fixture"}
    linear_damping: {value: [4.0, 6.0, 5.0, 0.07, 0.07, 0.07], source: "test fixture"}
    quadratic_damping: {value: [18.0, 21.0, 37.0, 1.5, 1.5, 1.5], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0, 0, 0]}, source: "test fixture"}
  jaw1:
    volume: {value: 3.0e-5, source: "test fixture"}
    center_of_buoyancy: {value: [0.03, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.03, 0, 0], rpy: [0, 0, 0]}, source: "test fixture"}
    added_mass: {value: [0.01, 0.03, 0.03, 0.0, 1.0e-5, 1.0e-5], source: "test fixture"}
    linear_damping: {value: [0.1, 0.3, 0.3, 0.0, 0.001, 0.001], source: "test fixture"}
    quadratic_damping: {value: [0.5, 1.0, 1.0, 0.0, 0.001, 0.001], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0, 0, 0]}, source: "test fixture"}
actuation:
  vehicle_force_limits: {value: [100.0, 100.0, 100.0, 10.0, 50.0, 50.0], source: "test fixture"}
  joint_friction: {value: {push_rod: 3.0, jaw1_joint: 0.01}, source: "test fixture"}
  joint_stop_stiffness: {value: 2000.0, source: "test fixture"}
  joint_stop_damping: {value: 20.0, source: "test fixture"}
  speed_governor_time_constant: {value: 0.005, source: "test fixture"}
