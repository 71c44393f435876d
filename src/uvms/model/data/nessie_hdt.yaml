# uvms model "nessie-hdt": hydrodynamics, restoring terms and actuation of the paper's system
# (Barbalata et al. 2018, Sec. 4). The rigid-body tree is in the URDF named below.
#
# Conventions (stated once, docs/conventions.md): body frames FRD, origin of the vehicle frame at its
# centre of buoyancy, world NED. Fossen / SNAME symbols. Every value is {value, source}.
#   added_mass:       the positive-definite added-mass matrix M_A = -[X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot]
#                     (6 diagonal entries, or a 6x6 matrix), about the body's hydrodynamic frame.
#   linear_damping:   D_l >= 0 so that the damping force is -D_l nu_r      (D_l = -[X_u, Y_v, ...])
#   quadratic_damping:D_q >= 0 so that the damping force is -D_q |nu_r| nu_r (D_q = -[X_uu, Y_vv, ...])
#   lift:             body lift -c u_r [0, v_r, w_r] at the centre of pressure (hydro frame), c >= 0
#   hydro_frame:      origin (xyz, body frame) and orientation (rpy) of the frame in which the
#                     coefficients above are expressed; its x axis is the body's long axis.
name: nessie-hdt
urdf: nessie_hdt.urdf
end_effector_frame: end_effector
environment:
  gravity: {value: 9.81, source: "standard gravity, as in the lab's vehicle_model.yaml (weight 588.6 N = 60 kg x 9.81)"}
  water_density: {value: 1025.0, source: "lab vehicle_model.yaml (sea water)"}
  current_W: {value: [0.0, 0.0, 0.0], source: "no current (paper, Sec. 5: currents are not simulated)"}
links:
  vehicle:
    volume: {value: 0.058637, source: "lab vehicle_model.yaml: buoyancy 589.6 N / (1025 kg/m^3 x 9.81 m/s^2). The paper's 1.1 m x 0.15 m would displace only 19 kg, impossible for a 60 kg vehicle that floats."}
    center_of_buoyancy: {value: [0.0, 0.0, 0.0], source: "lab vehicle_model.yaml"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "centre of buoyancy, body axes"}
    added_mass: {value: [6.0, 123.2, 123.2, 0.4076, 29.66, 29.66], source: "lab cylinder formulas with r = 0.15 m, L = 1.7 m: X_udot = -0.1 m; Y_vdot = Z_wdot = -pi rho r^2 L; K_pdot = -pi rho r^4 / 4; M_qdot = N_rdot = -pi rho r^2 L^3 / 12"}
    linear_damping: {value: [0.0, 0.0, 0.0, 2.2, 0.0, 0.0], source: "lab model has quadratic damping only. Roll (not actuated, K_pp = 0) would then never settle; estimate: K_p from a 0.3 damping ratio on the roll restoring mode, 2 x 0.3 x sqrt(588.6 N x 0.02 m x (0.675 + 0.41) kg m^2) = 2.2 N m s"}
    quadratic_damping: {value: [31.8086, 222.8960, 263.4225, 0.0, 40.5265, 40.5265], source: "lab vehicle_model.yaml, [-X_uu, -Y_vv, -Z_ww, -K_pp, -M_qq, -N_rr]"}
    lift: {value: {coefficient: 55.35, center_of_pressure: [-0.41, 0.0, 0.0]}, source: "estimate: Prestero (2001) body lift Y_uvl = Z_uwl = -1/2 rho d^2 c_ydbeta, d = 0.30 m, c_ydbeta = 1.2 (Hoerner); centre of pressure -0.24 L as on REMUS (x_cp = -0.321 m for L = 1.33 m)"}
  link1:
    volume: {value: 1.756098e-03, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.04], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.04], rpy: [0.0, -1.5707963268, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.12623, 1.2623, 1.2623, 0.00015463, 0.00067322, 0.00067322], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.08 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 6.314, 6.314, 0, 0.00010102, 0.00010102], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  link2:
    volume: {value: 2.282927e-03, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.175, 0.0, 0.0], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.175, 0.0, 0.0], rpy: [0.0, 0.0000000000, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.55225, 5.5225, 5.5225, 0.00067651, 0.056376, 0.056376], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.35 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 27.624, 27.624, 0, 0.037012, 0.037012], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  link3:
    volume: {value: 1.931707e-03, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.15, 0.0, 0.0], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.15, 0.0, 0.0], rpy: [0.0, 0.0000000000, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.47336, 4.7336, 4.7336, 0.00057987, 0.035502, 0.035502], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.3 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 23.678, 23.678, 0, 0.019978, 0.019978], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  link4:
    volume: {value: 8.780488e-04, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.04, 0.0, 0.0], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.04, 0.0, 0.0], rpy: [0.0, 0.0000000000, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.12623, 1.26229, 1.26229, 1.546e-04, 6.73222e-04, 6.73222e-04], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.08 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 6.3140, 6.3140, 0.0, 1.0102e-04, 1.0102e-04], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  link5:
    volume: {value: 6.146341e-04, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.02, 0.0, 0.0], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.02, 0.0, 0.0], rpy: [0.0, 0.0000000000, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.06311, 0.63115, 0.63115, 7.732e-05, 8.41528e-05, 8.41528e-05], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.04 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 3.1570, 3.1570, 0.0, 6.3140e-06, 6.3140e-06], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  link6:
    volume: {value: 4.390244e-04, source: "estimate: 0.9 x mass / rho, a slightly heavy arm in water (0.9 kg of 9 kg). A solid r = 0.07 m envelope over 0.8 m would displace 12.6 kg and float the arm with +35 N; see docs/model.md"}
    center_of_buoyancy: {value: [0.015, 0.0, 0.0], source: "estimate: centre of the link cylinder"}
    hydro_frame: {value: {xyz: [0.015, 0.0, 0.0], rpy: [0.0, 0.0000000000, 0.0]}, source: "link cylinder centre, x along the link"}
    added_mass: {value: [0.04734, 0.47336, 0.47336, 5.799e-05, 3.55020e-05, 3.55020e-05], source: "estimate, strip theory on a cylinder r = 0.07 m (paper), L = 0.03 m: cross-flow pi rho r^2 L, axial 0.1 of it (as X_udot = -0.1 m above), pitch/yaw pi rho r^2 L^3/12, roll 0.1 pi rho r^4 L / 4"}
    linear_damping: {value: [0.5, 0.5, 0.5, 0.002, 0.002, 0.002], source: "estimate: small laminar term so a link at rest still has damping; the quadratic term dominates above 0.05 m/s"}
    quadratic_damping: {value: [6.3115, 2.3678, 2.3678, 0.0, 1.9978e-06, 1.9978e-06], source: "estimate: 1/2 rho Cd A; axial Cd = 0.8 on the end disc pi r^2, cross-flow Cd = 1.1 on 2 r L, rotation by strip theory 1/2 rho Cd 2r L^4/32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
actuation:
  vehicle_force_limits: {value: [78.48, 63.21, 61.33, 0.0, 41.40, 51.97], source: "lab thrusters_config.py, max generalised force [X, Y, Z, K, M, N] in N and N m; roll has no authority"}
  thrusters:
    value:
      - {name: fwd-port, xyz: [-0.325, -0.185, 0.0], direction: [1.0, 0.0, 0.0], max_forward: 39.24, max_reverse: 39.24}
      - {name: fwd-stbd, xyz: [-0.325, 0.185, 0.0], direction: [1.0, 0.0, 0.0], max_forward: 39.24, max_reverse: 39.24}
      - {name: lat-rear, xyz: [-0.730, 0.093, -0.052], direction: [0.0, 1.0, 0.0], max_forward: 31.605, max_reverse: 31.605}
      - {name: lat-front, xyz: [0.530, -0.080, 0.053], direction: [0.0, 1.0, 0.0], max_forward: 31.605, max_reverse: 31.605}
      - {name: vert-rear, xyz: [-0.625, 0.0, 0.104], direction: [0.0, 0.0, 1.0], max_forward: 30.665, max_reverse: 30.665}
      - {name: vert-front, xyz: [0.435, 0.0, 0.075], direction: [0.0, 0.0, 1.0], max_forward: 30.665, max_reverse: 30.665}
    source: "Nessie VII's six thrusters, body frame FRD: positions = the lab CAD, m from the vehicle centre (vehicle_core; docs/sources.md, Nessie VII); directions = the pair's name (forward +x, lateral +y, vertical +z); limit per thruster = the lab's generalised limit of the pair's axis (thrusters_config.py: X 78.48, Y 63.21, Z 61.33 N) over two, both ways. The 41.4 N m pitch limit above is not reached by these: the vertical pair gives 30.665 x (0.625 + 0.435) = 32.5 N m"
  thruster_response: {value: {cutoff_hz: 0.55, delay_s: 0.1}, source: "vehicle_core (docs/sources.md, Nessie VII): Nessie's thruster response seen at 10 Hz, a first-order low-pass at 0.55 Hz after a one-sample delay (one sample at 10 Hz = 0.1 s); the rate limits it also lists are not modelled"}
  joint_friction: {value: {shoulder_yaw: 5.0, shoulder_pitch: 5.0, elbow_pitch: 4.0, wrist_roll: 2.0, wrist_pitch: 2.0, tool_roll: 1.0}, source: "estimate: viscous friction of high-ratio (harmonic) joint drives, N m s/rad, which makes the distal joints of the real arm nearly non-backdrivable; with frictionless joints the 0.1 kg m^2-class wrist buckles against a pushed contact in about 30 ms, faster than any 10 Hz controller (docs/model.md)"}
  joint_stop_stiffness: {value: 2000.0, source: "estimate: stiff rubber end stop, N m/rad"}
  joint_stop_damping: {value: 2.0, source: "estimate, N m s/rad, bounded by the explicit RK4 step: D dt / I_j must stay below ~2 for the lightest joint (tool roll, I = 1.3e-3 kg m^2, dt = 1 ms); 20 made a wrist hitting its stop rebound with 28x the kinetic energy"}
  speed_governor_time_constant: {value: 0.005, source: "estimate: a joint drive at its 0.75 rad/s limit (paper) brakes back to the limit within about 5 ms"}


# Nessie VII's sensor suite (docs/sensing.md). No noise, rate or latency figures of Nessie's own
# sensors were found in the Ocean Systems Laboratory's publications, so each value is chosen: the
# BlueROV2 Heavy's suite (bluerov2_alpha5.yaml, with its sources), which stands for the same class
# of sensors (MEMS IMU, pressure depth, a DVL, an acoustic fix), with the DVL at the vehicle origin.
sensors:
  imu:
    rate_hz: {value: 50.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): the rate the companion computer reads the IMU at (the Navigator samples it at ~1 kHz; 50 Hz is a common MAVLink IMU stream rate); the controllers take the newest gyro reading as the angular rate, up to 1/rate + latency old at a control tick: at 20 Hz that 55 ms lag destabilised the coupled strategy's passive roll once the arm's joint rates came from its drives (35 deg tilt in the approach; 5.7 deg at 50 Hz; docs/results/sensing/sensing.md). Between the 10 Hz control ticks the truth is interpolated linearly; the noise density sets the noise at any rate"}
    latency_s: {value: 0.005, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one 200 Hz autopilot loop between the sample and its output"}
    gyro_noise_density: {value: 6.98e-05, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): data sheet: TDK ICM-20602 (the Navigator's IMU), rate noise spectral density 0.004 dps/sqrt(Hz) = 6.98e-5 rad/s/sqrt(Hz)"}
    gyro_bias_random_walk: {value: 4.0e-06, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): not in the ICM-20602 data sheet; Kalibr's example value for a consumer MEMS IMU (gyroscope_random_walk 4e-6 rad/s^2/sqrt(Hz))"}
    gyro_bias_initial: {value: 0.0017, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): a residual 0.1 deg/s after the autopilot's gyro calibration at start-up (the data sheet's +-1 deg/s is before calibration)"}
    accel_noise_density: {value: 0.00098, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): data sheet: TDK ICM-20602, accelerometer noise spectral density 100 ug/sqrt(Hz) = 9.8e-4 m/s^2/sqrt(Hz)"}
    accel_bias_random_walk: {value: 0.0002, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): not in the data sheet; Kalibr's example value for a consumer MEMS IMU (accelerometer_random_walk 2e-4 m/s^3/sqrt(Hz))"}
    accel_bias_initial: {value: 0.02, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 2 mg residual after the autopilot's accelerometer calibration (the data sheet's +-25 mg zero-g offset is before it)"}
  ahrs:
    rate_hz: {value: 20.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): a common ArduSub ATTITUDE stream rate for a companion computer"}
    latency_s: {value: 0.02, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one autopilot-to-companion message period at 50 Hz"}
    roll_pitch_noise_rad: {value: 0.0035, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 0.2 deg, a MEMS AHRS levelled by its accelerometer"}
    heading_noise_rad: {value: 0.0087, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 0.5 deg; magnetic heading near a steel-framed rig is worse than roll and pitch"}
    heading_drift_rad_per_s: {value: 5.8e-05, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Water Linked, A50 dead-reckoning page: its IMU's yaw drifts 0.1-0.3 deg/min after gyro calibration; the middle, 0.2 deg/min = 5.8e-5 rad/s"}
  depth:
    rate_hz: {value: 20.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): ArduSub reads the Bar30 at ~20 Hz at the MS5837's highest oversampling (conversion 18 ms)"}
    latency_s: {value: 0.02, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one conversion period of the MS5837 at OSR 8192 (18 ms data sheet, rounded up)"}
    noise_m: {value: 0.002, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): data sheet: TE MS5837-30BA (the Bar30's sensor), resolution 0.2 mbar RMS at OSR 8192 = 20 Pa / (1025 kg/m^3 x 9.81 m/s^2) = 2.0 mm of sea water"}
  dvl:
    rate_hz: {value: 8.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Water Linked A50 range modes: ~15 Hz at 0.05-0.6 m falling to 2-4 Hz above 15 m (docs/sources.md, Sensors); chosen 8 Hz for the 5-8 m altitude of the scenarios above a seabed at 5 m"}
    latency_s: {value: 0.03, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): the ping, its processing and the serial/ethernet report, a fraction of the 0.125 s ping period"}
    xyz: {value: [0.0, 0.0, 0.15], source: "chosen: no mount published; on the hull's underside below the vehicle origin (hull radius 0.15 m)"}
    beam_angle_rad: {value: 0.3927, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 22.5 deg beam tilt from the vertical, the A50's transducer layout (not in the gathered data sheet facts)"}
    noise_floor_mps: {value: 0.005, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): the DAVE/WHOI DVL's beam-velocity noise 0.005 m/s (docs/sources.md, Sensors: other simulators' defaults)"}
    noise_fraction: {value: 0.01, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Blue Robotics forum 'DVL A50 accuracy': about 1% for the standard edition"}
    min_range_m: {value: 0.05, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Water Linked A50 data sheet: range 0.05-50 m"}
    max_range_m: {value: 50.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Water Linked A50 data sheet: range 0.05-50 m"}
    dropout_rate_per_s: {value: 0.01, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): no bottom-lock loss statistics are published for the A50; one random loss per 100 s of lock (bubbles, fish, a soft or steep bottom), so that a 150 s run sees one or two; used only with the scenario key dvl_faults"}
    dropout_mean_s: {value: 2.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): a loss lasts 2 s on average (16 pings at 8 Hz), exponentially distributed; used only with the scenario key dvl_faults"}
    spike_rate_per_s: {value: 0.05, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one outlier ping per 20 s (1 in 160 pings), a beam locked on a fish or the water column; used only with the scenario key dvl_faults"}
    spike_mps: {value: 0.5, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): an outlier 0.5 m/s off the true velocity, along a random direction: 100 times the noise floor, 20 times the vehicle speed of the approach; used only with the scenario key dvl_faults"}
  position:
    rate_hz: {value: 1.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): Water Linked UGPS: an acoustic position fix at about 1 Hz (docs/sources.md, Sensors)"}
    latency_s: {value: 0.3, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): acoustic travel over tens of metres (~0.03 s) plus the topside box's solution and its report to the vehicle; no figure published"}
    sigma_m: {value: 0.25, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): no UGPS G2 accuracy figure was found (docs/sources.md, Sensors); 0.25 m, about 1% of a 25 m slant range"}
  encoders:
    rate_hz: {value: 20.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): the Reach Alpha 5's serial protocol polled for 5 joints' positions and velocities at 20 Hz"}
    latency_s: {value: 0.01, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one request-reply over the Alpha 5's RS-485 link"}
    resolution_rad: {value: 0.00153, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): a 12-bit absolute encoder on the output side, 2 pi / 4096 rad (the HDT arm's resolution is not published)"}
    velocity_noise_rad_s: {value: 0.002, source: "chosen (the HDT arm's drives are not documented publicly): HDT's Adroit actuators are brushless servo drives with a motor-side encoder behind their gearbox, and a servo drive reports the velocity its own loop uses; the same figure as bluerov2-alpha5 (0.002 rad/s)"}
    velocity_resolution_rad_s: {value: 1.4e-05, source: "chosen (the HDT arm's drives are not documented publicly): HDT's Adroit actuators are brushless servo drives with a motor-side encoder behind their gearbox, and a servo drive reports the velocity its own loop uses; the same figure as bluerov2-alpha5 (1.4e-5 rad/s: a 12-bit motor-side encoder behind a ~2000:1 gearbox counted over the 0.05 s report period)"}
  wrench:
    rate_hz: {value: 50.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): a wrist force sensor read at 50 Hz (the truth is interpolated between the 10 Hz control ticks)"}
    latency_s: {value: 0.01, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): one read of the sensor's serial output"}
    force_noise_n: {value: 0.3, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 0.3 N per axis, a waterproof wrist load cell of ~200 N range at ~0.15% of full scale"}
    force_bias_n: {value: 2.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): 2 N per axis, the drift of a sealed strain-gauge sensor with depth and temperature; removed by taring at the start of the approach"}
    cutoff_hz: {value: 20.0, source: "chosen, as bluerov2-alpha5 (no Nessie figure found): the sensor's own anti-alias low-pass at 20 Hz, below its 50 Hz rate"}
  navigation:
    gate_probability: {value: 0.999999, source: "chosen: a reading whose normalised innovation squared is beyond the chi-square quantile of 1 - 1e-6 is rejected (30.7 for a 3-dof DVL ping, fix or attitude, 23.9 for a depth): a false alarm in a million consistent readings, about 1.5% of 150 s runs with sensing (~15,000 readings through both filters); at 1 - 1e-4 (21.1) an attitude reading of the nominal stiff case came to 0.89 of the gate in 40 s. A 0.5 m/s DVL outlier or a fix 1.5 m off is far beyond it (docs/sensing.md)"}
    dvl_timeout_s: {value: 2.0, source: "chosen: 16 missed pings at 8 Hz; without the DVL the velocity is aided by the 1 Hz acoustic fixes only (0.25 m), and its error grows past the 1 cm/s the holding-still criterion needs within about a second (docs/sensing.md)"}
    max_position_std_m: {value: 0.5, source: "chosen: twice the acoustic fix sigma (0.25 m); the map estimate stays near 0.1 m while fixes arrive (docs/sensing.md)"}
  contact:
    kinematic_sigma_m: {value: 0.001, source: "chosen (no repeatability of the HDT arm under load is published): 1 mm per axis at the tool point for the arm's calibration and its links bending under the push, beyond the encoders' resolution (taken as rounding noise, resolution / sqrt 12 per joint, through the arm's Jacobian; docs/sensing.md)"}
    point_random_walk_m_sqrt_s: {value: 0.0001, source: "chosen: the stuck contact point's creep, the tangential spring's deflection changing with the tangential load (a 2 N change against 1e5 N/m is 0.02 mm, against 1e3 N/m 2 mm, bounded): 0.55 mm over a 30 s hold"}
    stick_force_n: {value: 5.0, source: "chosen: 17 times the wrist sensor's 0.3 N noise and 2.5 times its 2 N bias, so neither a tare error nor noise enters a stick"}
    release_force_n: {value: 2.0, source: "chosen: below it the push has lifted off (the wrist sensor's bias sigma, 2 N)"}
    stick_ratio: {value: 0.45, source: "chosen: a tangential force within 0.45 of the normal one, inside the friction cone of a contact of mu_s 0.5 or more (the navigation does not know the object's friction: it assumes that much; a contact of less friction that slips is caught by the gate and the end-effector's speed)"}
    slip_ratio: {value: 0.5, source: "chosen: the edge of the assumed mu_s 0.5 cone: a stuck contact whose tangential force reaches it is about to slip and is released"}
    max_force_rate_n_s: {value: 20.0, source: "chosen: the normal force changing by less than 20 N/s over the dwell (the filtered force's noise gives ~0.5 N/s; the approach's ramp to F_des is faster): the push has settled"}
    max_speed_mps: {value: 0.02, source: "chosen: the end-effector at rest to 2 cm/s by the encoders and the estimate (the estimated velocity's error is ~1 cm/s) before a stick is entered"}
    dwell_s: {value: 0.5, source: "chosen: every stick condition held for 5 control periods before the aiding starts"}
    slip_speed_mps: {value: 0.01, source: "chosen: a stuck contact is released when the end-effector's tangential velocity by the DVL, the gyro and the drives (readings the aiding does not touch) averages more than 1 cm/s over slip_window_s: about 5 sigma of the 16 pings' mean of a DVL with 5 mm/s beams"}
    slip_window_s: {value: 2.0, source: "chosen: 16 DVL pings at 8 Hz; a slip of 1 cm/s has moved the point 2 cm when it is released"}
    release_rejections: {value: 3, source: "chosen: three consecutive contact measurements (0.15 s at the encoders' 20 Hz) rejected by the gate: the point has moved, the contact slips"}
scenario:
  stowed_posture: {value: [0.0, -1.4, 0.0, 0.0, 1.4, 0.0], source: "ours: the arm hanging below the vehicle like the paper's Fig. 3 (docs/scenario.md)"}
  working_posture: {value: [0.0, -0.6, 1.1, 0.0, -0.5, 0.0], source: "ours: the decoupled strategy's null-space posture, the arm bent forward below the vehicle (docs/scenario.md)"}
  hull: {value: {shape: cylinder, center: [0.0, 0.0, 0.0], radius: 0.15, length: 1.7}, source: "the lab's cylinder approximation of Nessie VII, r 0.150 m, L 1.700 m (vehicle_core conf/vehicle_model.yaml; docs/sources.md, Nessie VII), about the vehicle's origin along its x axis"}
  defaults:
    value: {gains: {"null": {posture_kp: [2.0, 2.0, 2.0, 2.0, 10.0, 2.0], posture_kd: [5.0, 5.0, 4.0, 2.0, 2.0, 1.0]}}}
    source: "ours, tuned on this arm: the posture stiffness is soft (2 N m/rad) on every joint but the wrist pitch, which holds the pushed arm against folding (50 N x 0.15 m to the tip ~ 8 N m/rad, so 10); the joint damping stands for the HDT drives' friction that feedback linearisation cancels, larger at the heavy shoulder joints (docs/control.md)"
