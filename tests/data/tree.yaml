# Test model for uvms: water on the tree of tree.urdf. Hydrodynamics on the vehicle, on the
# fixed (merged) camera link, on two arm links and one jaw; none on arm_mount, wrist, tool and
# the other jaw. Values are arbitrary but physical in size; sources say so.
name: tree-test
urdf: tree.urdf
end_effector_frame: tool
environment:
  gravity: {value: 9.81, source: "test fixture"}
  water_density: {value: 1000.0, source: "test fixture"}
  current_W: {value: [0.0, 0.0, 0.0], source: "test fixture"}
links:
  vehicle:
    volume: {value: 0.0125, source: "test fixture"}
    center_of_buoyancy: {value: [0.0, 0.0, -0.02], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.01, 0.0, 0.0], rpy: [0.0, 0.0, 0.1]}, source: "test fixture"}
    added_mass: {value: [5.5, 12.7, 14.6, 0.12, 0.15, 0.2], source: "test fixture"}
    linear_damping: {value: [4.0, 6.2, 5.2, 0.07, 0.07, 0.07], source: "test fixture"}
    quadratic_damping: {value: [18.2, 21.7, 37.0, 1.5, 1.5, 1.5], source: "test fixture"}
    lift: {value: {coefficient: 3.0, center_of_pressure: [-0.1, 0.0, 0.0]}, source: "test fixture"}
    ballast:
      value:
        - {name: lead, mass: 0.6, volume: 0.00005, xyz: [-0.1, 0.1, 0.12]}
        - {name: foam, mass: 0.05, volume: 0.0009, xyz: [0.0, -0.1, -0.05]}
      source: "test fixture"
  camera:
    volume: {value: 0.0004, source: "test fixture"}
    center_of_buoyancy: {value: [0.01, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.02, 0.0, 0.0], rpy: [0.0, 0.3, 0.0]}, source: "test fixture"}
    added_mass: {value: [[0.2, 0.01, 0, 0, 0, 0.002], [0.01, 0.3, 0, 0, 0, 0], [0, 0, 0.3, 0, 0, 0],
                         [0, 0, 0, 0.001, 0, 0], [0, 0, 0, 0, 0.002, 0], [0.002, 0, 0, 0, 0, 0.002]],
                 source: "test fixture: a full symmetric 6x6"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.01, 0.01, 0.01], source: "test fixture"}
    quadratic_damping: {value: [1.0, 2.0, 2.0, 0.01, 0.01, 0.01], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
  upper:
    volume: {value: 0.0006, source: "test fixture"}
    center_of_buoyancy: {value: [0.1, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.1, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [0.05, 0.6, 0.6, 0.0001, 0.002, 0.002], source: "test fixture"}
    linear_damping: {value: [0.3, 0.3, 0.3, 0.002, 0.002, 0.002], source: "test fixture"}
    quadratic_damping: {value: [0.3, 1.6, 1.6, 0.01, 0.02, 0.02], source: "test fixture"}
    lift: {value: {coefficient: 0.2, center_of_pressure: [0.05, 0.0, 0.0]}, source: "test fixture"}
  slider:
    volume: {value: 0.0003, source: "test fixture"}
    center_of_buoyancy: {value: [0.05, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.05, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [0.03, 0.3, 0.3, 0.0001, 0.001, 0.001], source: "test fixture"}
    linear_damping: {value: [0.2, 0.2, 0.2, 0.001, 0.001, 0.001], source: "test fixture"}
    quadratic_damping: {value: [0.2, 1.0, 1.0, 0.01, 0.01, 0.01], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
    ballast: {value: [{name: sensor, mass: 0.1, volume: 0.00002, xyz: [0.05, 0.01, 0.0]}], source: "test fixture"}
  jaw_left:
    volume: {value: 0.00002, source: "test fixture"}
    center_of_buoyancy: {value: [0.02, 0.0, 0.0], source: "test fixture"}
    hydro_frame: {value: {xyz: [0.02, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "test fixture"}
    added_mass: {value: [0.001, 0.01, 0.01, 0.00001, 0.00001, 0.00001], source: "test fixture"}
    linear_damping: {value: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0], source: "test fixture"}
    quadratic_damping: {value: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0], source: "test fixture"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "test fixture"}
actuation:
  vehicle_force_limits: {value: [80.0, 80.0, 80.0, 20.0, 20.0, 20.0], source: "test fixture"}
  joint_friction: {value: {yaw: 0.5, extend: 2.0, roll: 0.1}, source: "test fixture; jaws frictionless"}
  joint_stop_stiffness: {value: 2000.0, source: "test fixture"}
  joint_stop_damping: {value: 2.0, source: "test fixture"}
  speed_governor_time_constant: {value: 0.005, source: "test fixture"}
