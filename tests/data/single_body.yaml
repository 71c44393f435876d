# Test fixture: a lone vehicle (nb = 1, no arm). Round numbers, all made up for the tests.
# Neutrally buoyant (rho V = m = 50 kg), centre of buoyancy 5 cm above the centre of gravity
# (NED: z down, so cob z = -0.05), diagonal added mass, hydro frame = body frame.
name: single-body
urdf: single_body.urdf
end_effector_frame: end_effector
environment:
  gravity: {value: 9.81, source: "test fixture"}
  water_density: {value: 1000.0, source: "test fixture (fresh water)"}
  current_W: {value: [0.0, 0.0, 0.0], source: "test fixture"}
links:
  vehicle:
    volume: {value: 0.05, source: "test fixture: neutral buoyancy, 50 kg / 1000 kg/m^3"}
    center_of_buoyancy: {value: [0.0, 0.0, -0.05], source: "test fixture: 5 cm above the CoG"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [5.0, 40.0, 40.0, 0.5, 6.0, 6.0], source: "test fixture"}
    linear_damping: {value: [5.0, 10.0, 10.0, 3.0, 5.0, 5.0], source: "test fixture"}
    quadratic_damping: {value: [30.0, 100.0, 100.0, 1.0, 20.0, 20.0], source: "test fixture"}
    lift: {value: {coefficient: 10.0, center_of_pressure: [-0.3, 0.0, 0.0]}, source: "test fixture"}
actuation:
  vehicle_force_limits: {value: [100.0, 100.0, 100.0, 0.0, 50.0, 50.0], source: "test fixture"}
  joint_friction: {value: {}, source: "test fixture: no arm joints"}
  joint_stop_stiffness: {value: 2000.0, source: "test fixture"}
  joint_stop_damping: {value: 20.0, source: "test fixture"}
  speed_governor_time_constant: {value: 0.005, source: "test fixture"}
