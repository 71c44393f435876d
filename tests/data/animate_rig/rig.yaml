# Test fixture for `uvms animate`: the rig of rig.urdf with made-up hydrodynamics.
name: animate-rig
urdf: rig.urdf
end_effector_frame: tool
environment:
  gravity: {value: 9.81, source: "test fixture"}
  water_density: {value: 1000.0, source: "test fixture"}
  current_W: {value: [0.0, 0.0, 0.0], source: "test fixture"}
bodies:
  hull:
    volume: {value: 0.02, source: "test fixture"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [1.0, 1.0, 1.0, 0.01, 0.01, 0.01], source: "test fixture"}
    linear_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    quadratic_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
  upper:
    volume: {value: 0.0015, source: "test fixture"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [1.0, 1.0, 1.0, 0.01, 0.01, 0.01], source: "test fixture"}
    linear_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    quadratic_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
  fore:
    volume: {value: 0.0006, source: "test fixture"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [1.0, 1.0, 1.0, 0.01, 0.01, 0.01], source: "test fixture"}
    linear_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    quadratic_damping: {value: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
actuation:
  vehicle_force_limits: {value: [50.0, 50.0, 50.0, 10.0, 10.0, 10.0], source: "test fixture"}
  joint_friction: {value: [0.1, 0.1], source: "test fixture"}
  joint_stop_stiffness: {value: 500.0, source: "test fixture"}
  joint_stop_damping: {value: 5.0, source: "test fixture"}
  speed_governor_time_constant: {value: 0.005, source: "test fixture"}
