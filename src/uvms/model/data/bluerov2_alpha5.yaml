# uvms model "bluerov2-alpha5": the Hinsdale 2023 pool rig (BlueROV2 Heavy with ballast and foam
# carrying a Reach Alpha 5), the robot of docs/validation.md. The rigid-body tree is in the URDF
# named below (derived from the rig's URDF, MIT licence, Copyright (c) 2023 Hannah Kolano:
# LICENSE-hinsdale beside this file).
#
# Values whose source begins "identified from 49 runs" were fitted by uvms identify to the pool
# recordings (docs/validation.md); each such source keeps the published value and its source.
#
# Conventions (docs/conventions.md): body frames FRD, world NED, Fossen/SNAME symbols, SI. The
# source's values are FLU (ROS); every vehicle-frame position below is converted once,
# (x, y, z)_FLU -> (x, -y, -z)_FRD. Arm link frames are the source's own (the URDF's arm mount
# carries the rotation), so arm-link values are copied unchanged.
#   added_mass:        M_A = -[X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot] (6 diagonal or 6x6), hydro frame
#   linear_damping:    D_l >= 0, force -D_l nu_r;  quadratic_damping: D_q >= 0, force -D_q |nu_r| nu_r
#   ballast:           point masses (kg) with displaced volume (m^3) at xyz (link frame)
# Sources (short names; docs/validation.md has the full references):
#   source   = Kolano's model of this rig (hkolano/UVMS-SysID-with-EAs: MagicNumBlueROVHardware.jl,
#              MagicNumAlpha.jl, ConstMagicNums.jl; docs/sources.md, The Hinsdale pool trials)
#   Wu 2018  = C.-J. Wu, "6-DoF modelling and control of a remotely operated vehicle", MSc thesis,
#              Flinders University, Tables 5.1-5.2 (BlueROV2)
#   vB 2022  = von Benzon et al., "An Open-Source Benchmark Simulator: Control of a BlueROV2
#              Underwater Robot", J. Mar. Sci. Eng. 10 (2022) 1898, Table A1 (BlueROV2 Heavy)
name: bluerov2-alpha5
urdf: bluerov2_alpha5.urdf
end_effector_frame: r5m_jaw
recordings: {value: [hinsdale-2023], source: "the pool trials of this rig at the O.H. Hinsdale Wave Research Laboratory, August 2023 (hkolano/UVMS-SysID-with-EAs, data/hinsdale-data-2023, MIT licence; read by uvms.recordings.hinsdale)"}
environment:
  gravity: {value: 9.81, source: "standard gravity, as in the source (ConstMagicNums.jl)"}
  water_density: {value: 997.0, source: "source (ConstMagicNums.jl): fresh water of the Hinsdale tank"}
  current_W: {value: [0.0, 0.0, 0.0], source: "still tank water (the trials were in the O.H. Hinsdale wave lab, no waves made)"}
links:
  vehicle_frame:
    volume: {value: 0.0134461, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: volume = 0.0134461 +- 2.1578e-05 (1 sigma; published 0.0131214). Published: source: vehicle buoyancy 13.082 kg x g, V = 13.082 kg / 997 kg/m^3 (ballast and foam separate, below)"}
    center_of_buoyancy: {value: [0.0131183, 0.00194117, -0.0352994], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: cob_x = 0.0131183 +- 0.000387238 (1 sigma; published 0.0074); cob_y = 0.00194117 +- 0.000128201 (1 sigma; published 0); cob_z = -0.0352994 +- 0.000764976 (1 sigma; published -0.02). Published: source: (0.0074, 0, 0.02) m FLU, 2 cm above the centre of gravity"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "vehicle frame (the published coefficients are about the body axes at the origin)"}
    added_mass: {value: [5.5, 12.7, 14.57, 0.372103, 0.372103, 0.12], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: added_inertia: x 3.10085 +- 0.106982 (1 sigma) on the published values. Published: Wu 2018 (diagonal 6x6; also the source's choice for this rig, which folds its mean into the URDF mass). vB 2022's Heavy set [6.36, 7.12, 18.68, 0.189, 0.135, 0.222] is compared on the pool runs in docs/validation.md"}
    linear_damping: {value: [4.03, 6.22, 6.96475, 0.231444, 0.249823, 0.07], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: heave_damping: x 1.34455 +- 0.0099502 (1 sigma) on the published values; roll_damping = 0.231444 +- 0.0149694 (1 sigma; published 0.07); pitch_damping = 0.249823 +- 0.0126127 (1 sigma; published 0.07). Published: Wu 2018 (the source's choice for this rig); vB 2022's Heavy set [13.7, 0, 33, 0, 0.8, 0] differs by up to 6x"}
    quadratic_damping: {value: [18.18, 21.66, 49.7348, 1.55, 1.55, 1.55], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: heave_damping: x 1.34455 +- 0.0099502 (1 sigma) on the published values. Published: Wu 2018 (the source's choice for this rig); vB 2022's Heavy [141, 217, 190, 1.19, 0.47, 1.5]"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "none in either published set nor the source (a bluff open frame, no lifting body)"}
    ballast:
      value:
        - {name: counter_arm_weight, mass: 0.362112, volume: 3.19322e-05, xyz: [-0.20, -0.165, 0.075]}
        - {name: bottom_weight_port, mass: 0.181056, volume: 1.59661e-05, xyz: [-0.0975, -0.1275, 0.1325]}
        - {name: bottom_weight_starboard, mass: 0.181056, volume: 1.59661e-05, xyz: [-0.0975, 0.1275, 0.1325]}
        - {name: dvl, mass: 0.0771164, volume: 6.80039e-06, xyz: [-0.1887, -0.0439, 0.0595]}
        - {name: dvl_bracket, mass: 0.112880, volume: 9.95419e-06, xyz: [-0.1542, -0.0439, 0.0795]}
        - {name: foam_port, mass: 0.0778899, volume: 0.000943105, xyz: [0.0, -0.11, -0.027]}
        - {name: foam_starboard, mass: 0.0778899, volume: 0.000984002, xyz: [0.0, 0.11, -0.027]}
      source: "source (marked 'guess' there), positions FLU -> FRD. Its water weights (3.24, 1.62, 1.62, 0.69, 1.01 N) are kept exactly with lead (11340 kg/m^3): m = W / (g (1 - 997/11340)), V = m / 11340; its foam buoyancies (8.46, 8.86 N) exactly with V = (F/g + m)/997, the foam mass m = 0.0779 kg each closing the measured 14.24 kg = 13.17 (vehicle) + 0.914 (weights) + 2 x 0.0779"
  r5m_base_link:
    volume: {value: 0.000102411, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: 0.202 L"}
    center_of_buoyancy: {value: [-0.075, -0.006, -0.003], source: "estimate: the source gives none for the base; its centre of gravity"}
    hydro_frame: {value: {xyz: [-0.075, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "centre of the URDF collision cylinder (r 0.02 m, L 0.150 m, axis x), link axes"}
    added_mass: {value: [0.016705, 0.18793, 0.18793, 0.0, 0.00035237, 0.00035237], source: "estimate, strip theory on the collision cylinder r = 0.02 m, L = 0.150 m, axis x, rho = 997: cross-flow rho pi r^2 L, axial that of a sphere of radius r (2/3 pi rho r^3), pitch/yaw rho pi r^2 L^3 / 12, roll 0 (circular section)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: none (the base is fixed to the vehicle; its drag is in the vehicle's)"}
    quadratic_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: source: none (as above)"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  r5m_shoulder_link:
    volume: {value: 9.1257e-06, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: 0.018 L"}
    center_of_buoyancy: {value: [-0.001, -0.003, 0.032], source: "source (MagicNumAlpha.jl)"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.010], rpy: [0.0, 0.0, 0.0]}, source: "centre of the URDF collision cylinder (r 0.02 m, L 0.066 m, axis z), link axes"}
    added_mass: {value: [0.082689, 0.082689, 0.016705, 3.0016e-05, 3.0016e-05, 0.0], source: "estimate, strip theory on the collision cylinder r = 0.02 m, L = 0.066 m, axis z: cross-flow rho pi r^2 L, axial 2/3 pi rho r^3, rotations rho pi r^2 L^3 / 12 about x and y, 0 about the axis"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: quadratic drag only"}
    quadratic_damping: {value: [0.704774, 0.704774, 0.813201, 6.33185e-06, 6.33185e-06, 0.0], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: translation: source (MagicNumAlpha.jl, link axes); rotation: estimate, strip theory of the same cross-flow drag, D_rot = D_lat L^3 / 32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  r5m_upper_arm_link:
    volume: {value: 0.000102918, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: 0.203 L"}
    center_of_buoyancy: {value: [0.073, 0.0, -0.002], source: "source (MagicNumAlpha.jl)"}
    hydro_frame: {value: {xyz: [0.075, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "centre of the URDF collision cylinder (r 0.02 m, L 0.145 m, along x within 0.27 rad), link axes"}
    added_mass: {value: [0.016705, 0.18167, 0.18167, 0.0, 0.00031829, 0.00031829], source: "estimate, strip theory on the collision cylinder r = 0.02 m, L = 0.145 m, axis x: cross-flow rho pi r^2 L, axial 2/3 pi rho r^3, pitch/yaw rho pi r^2 L^3 / 12, roll 0"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: quadratic drag only"}
    quadratic_damping: {value: [0.813201, 4.33707, 4.33707, 0.0, 0.000413187, 0.000413187], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: translation: source (MagicNumAlpha.jl, link axes); rotation: estimate, strip theory D_rot = D_lat L^3 / 32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  r5m_forearm_link:
    volume: {value: 1.26746e-05, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: elbow 0.025 L"}
    center_of_buoyancy: {value: [0.003, 0.001, -0.017], source: "source (MagicNumAlpha.jl, elbow)"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "centre of the URDF collision cylinder (r 0.02 m, L 0.040 m, axis z), link axes"}
    added_mass: {value: [0.050115, 0.050115, 0.016705, 6.682e-06, 6.682e-06, 0.0], source: "estimate, strip theory on the collision cylinder r = 0.02 m, L = 0.040 m, axis z: cross-flow rho pi r^2 L, axial 2/3 pi rho r^3, rotations rho pi r^2 L^3 / 12 about x and y, 0 about the axis"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: quadratic drag only"}
    quadratic_damping: {value: [0.704774, 0.813201, 0.704774, 1.6264e-06, 1.6264e-06, 0.0], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: translation: source (MagicNumAlpha.jl, elbow, link axes); rotation: estimate, strip theory D_rot = D_lat L^3 / 32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  r5m_wrist_link:
    volume: {value: 7.85824e-05, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: 0.155 L"}
    center_of_buoyancy: {value: [0.0, 0.0, -0.098], source: "source (MagicNumAlpha.jl)"}
    hydro_frame: {value: {xyz: [0.0, 0.0, -0.070], rpy: [0.0, 0.0, 0.0]}, source: "centre of the URDF collision cylinder (r 0.02 m, L 0.140 m, axis z), link axes"}
    added_mass: {value: [0.17540, 0.17540, 0.016705, 0.00028649, 0.00028649, 0.0], source: "estimate, strip theory on the collision cylinder r = 0.02 m, L = 0.140 m, axis z: cross-flow rho pi r^2 L, axial 2/3 pi rho r^3, rotations rho pi r^2 L^3 / 12 about x and y, 0 about the axis"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: quadratic drag only"}
    quadratic_damping: {value: [4.8792, 4.8792, 0.813201, 0.000418392, 0.000418392, 0.0], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: translation: source (MagicNumAlpha.jl, link axes); rotation: estimate, strip theory D_rot = D_lat L^3 / 32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "a circular cylinder in cross-flow has no mean lift"}
  r5m_jaw:
    volume: {value: 1.01397e-05, source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_volume: x 0.506983 +- 0.034641 (1 sigma) on the published values. Published: source: jaw 0.02 L"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.005], source: "estimate: between the two jaws' centres of gravity (URDF)"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.005], rpy: [0.0, 0.0, 0.0]}, source: "estimate: the jaw pair as one cylinder along z centred between the jaws"}
    added_mass: {value: [0.062643, 0.062643, 0.016705, 1.3051e-05, 1.3051e-05, 0.0], source: "estimate, strip theory on a cylinder r = 0.02 m, L = 0.05 m, axis z enclosing the jaw pair: cross-flow rho pi r^2 L, axial 2/3 pi rho r^3, rotations rho pi r^2 L^3 / 12"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "source: quadratic drag only"}
    quadratic_damping: {value: [0.135533, 0.135533, 0.135533, 5.42134e-07, 5.42134e-07, 0.0], source: "identified from 49 runs (baseline1 ... traj_alt_011-2) by uvms identify, training median RMSE roll 0.55 deg, pitch 0.51 deg, depth 0.040 m: arm_drag: x 2.71067 +- 0.0704218 (1 sigma) on the published values. Published: translation: source (MagicNumAlpha.jl, jaw); rotation: estimate, strip theory D_rot = D_lat L^3 / 32"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "no lifting surface"}
actuation:
  vehicle_force_limits: {value: [85.97, 85.97, 121.6, 26.51, 14.59, 22.96], source: "from the thrusters below at 30.4 N each: X = Y = 4 x 0.707 x 30.4, Z = 4 x 30.4, K = 4 x 0.218 x 30.4, M = 4 x 0.12 x 30.4, N = 4 x 0.1888 x 30.4 (N, N m)"}
  thrusters:
    value:
      - {name: t1, xyz: [0.156, 0.111, 0.085], direction: [0.7071, -0.7071, 0.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t2, xyz: [0.156, -0.111, 0.085], direction: [0.7071, 0.7071, 0.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t3, xyz: [-0.156, 0.111, 0.085], direction: [-0.7071, -0.7071, 0.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t4, xyz: [-0.156, -0.111, 0.085], direction: [-0.7071, 0.7071, 0.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t5, xyz: [0.12, 0.218, 0.0], direction: [0.0, 0.0, -1.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t6, xyz: [0.12, -0.218, 0.0], direction: [0.0, 0.0, 1.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t7, xyz: [-0.12, 0.218, 0.0], direction: [0.0, 0.0, 1.0], max_forward: 30.4, max_reverse: 30.4}
      - {name: t8, xyz: [-0.12, -0.218, 0.0], direction: [0.0, 0.0, -1.0], max_forward: 30.4, max_reverse: 30.4}
    source: "BlueROV2 Heavy, 8 x T200, body frame FRD: directions = the force rows of the configuration matrix of edxmorgan/diff_uv usage/blue_rov.py; positions vB 2022 (horizontal (+-0.156, +-0.111, 0.085), vertical (+-0.12, +-0.218, 0) m), which reproduce that matrix's moment rows r x d exactly; thrust limit F(+-1) = +-30.4 N of vB 2022's T200 curve F(V) = -140.3 V^9 + 389.9 V^7 - 404.1 V^5 + 176 V^3 + 8.9 V"
  thruster_response: {value: {cutoff_hz: 3.98, delay_s: 0.0}, source: "estimate (no published T200 response: Blue Robotics has the static thrust, current and voltage charts but no time- or frequency-domain model, github.com/ArduPilot/ardupilot/issues/9807, and no transfer function for one thruster, discuss.bluerobotics.com/t/10548): one first-order lag with time constant 0.04 s, f_c = 1 / (2 pi 0.04 s) = 3.98 Hz, lumping (a) the command reaching the spinning propeller, ~20-30 ms (Blue Robotics' estimate for a Basic ESC that acts on every PWM pulse, 100-400 Hz: discuss.bluerobotics.com/t/11112) and (b) the spin-up: our estimate for the rotor, 76 mm propeller and entrained water, J ~ 5e-5 kg m^2, at ~3800 rpm and ~300 W of shaft power (Q ~ 0.75 N m): the speed loop's time constant J w / (2 Q) ~ 0.013 s (MarineGym's T200 model, Marine-RL/MarineGym marinegym/robots/assets/usd/BlueROVHeavy/BlueROVHeavy.yaml, also uses 0.01 s for the rotor speed). The slower end of those figures is taken (a slower actuator is the cautious side for a controller). No whole-sample delay: 30 ms is under a third of a 10 Hz control period, and a lag of the same time constant represents such a short delay (e^-sT ~ 1 / (1 + sT) for w T << 1)"}
  joint_friction: {value: {r5m_joint5: 1.0, r5m_joint4: 1.0, r5m_joint3: 1.0, r5m_joint2: 0.2}, source: "estimate: the Alpha 5's high-ratio drives (gear ratios 2253.54 and 340.4, Kolano's MagicNumAlpha.jl; docs/sources.md, Reach Alpha 5) are barely backdrivable; irrelevant to a replay, where the joints are prescribed"}
  joint_stop_stiffness: {value: 100.0, source: "estimate, N m/rad: bounded by the explicit RK4 step for the lightest joint (wrist roll, I = 4.7e-5 kg m^2): sqrt(k / I) dt < 2.8 at dt = 1 ms needs k < 370"}
  joint_stop_damping: {value: 0.05, source: "estimate, N m s/rad: D dt / I < 2 for the wrist roll (I = 4.7e-5 kg m^2) at dt = 1 ms needs D < 0.094"}
  speed_governor_time_constant: {value: 0.005, source: "estimate: a joint drive at its speed limit brakes back to it within about 5 ms (as nessie-hdt)"}
# The BlueROV2 Heavy's sensor suite (docs/sensing.md): Navigator IMU, ArduSub attitude, Bar30
# depth, Water Linked A50 DVL and UGPS, the Alpha 5's encoders, a wrist force sensor. "data sheet"
# figures are the chips' own; "chosen" ones are our choices where no figure was found, with the reason.
sensors:
  imu:
    rate_hz: {value: 50.0, source: "chosen: the rate the companion computer reads the IMU at (the Navigator samples it at ~1 kHz; 50 Hz is a common MAVLink IMU stream rate); the controllers take the newest gyro reading as the angular rate, up to 1/rate + latency old at a control tick: at 20 Hz that 55 ms lag destabilised the coupled strategy's passive roll once the arm's joint rates came from its drives (35 deg tilt in the approach; 5.7 deg at 50 Hz; docs/results/sensing/sensing.md). Between the 10 Hz control ticks the truth is interpolated linearly; the noise density sets the noise at any rate"}
    latency_s: {value: 0.005, source: "chosen: one 200 Hz autopilot loop between the sample and its output"}
    gyro_noise_density: {value: 6.98e-05, source: "data sheet: TDK ICM-20602 (the Navigator's IMU), rate noise spectral density 0.004 dps/sqrt(Hz) = 6.98e-5 rad/s/sqrt(Hz)"}
    gyro_bias_random_walk: {value: 4.0e-06, source: "chosen: not in the ICM-20602 data sheet; Kalibr's example value for a consumer MEMS IMU (gyroscope_random_walk 4e-6 rad/s^2/sqrt(Hz))"}
    gyro_bias_initial: {value: 0.0017, source: "chosen: a residual 0.1 deg/s after the autopilot's gyro calibration at start-up (the data sheet's +-1 deg/s is before calibration)"}
    accel_noise_density: {value: 0.00098, source: "data sheet: TDK ICM-20602, accelerometer noise spectral density 100 ug/sqrt(Hz) = 9.8e-4 m/s^2/sqrt(Hz)"}
    accel_bias_random_walk: {value: 0.0002, source: "chosen: not in the data sheet; Kalibr's example value for a consumer MEMS IMU (accelerometer_random_walk 2e-4 m/s^3/sqrt(Hz))"}
    accel_bias_initial: {value: 0.02, source: "chosen: 2 mg residual after the autopilot's accelerometer calibration (the data sheet's +-25 mg zero-g offset is before it)"}
  ahrs:
    rate_hz: {value: 20.0, source: "chosen: a common ArduSub ATTITUDE stream rate for a companion computer"}
    latency_s: {value: 0.02, source: "chosen: one autopilot-to-companion message period at 50 Hz"}
    roll_pitch_noise_rad: {value: 0.0035, source: "chosen: 0.2 deg, a MEMS AHRS levelled by its accelerometer"}
    heading_noise_rad: {value: 0.0087, source: "chosen: 0.5 deg; magnetic heading near a steel-framed rig is worse than roll and pitch"}
    heading_drift_rad_per_s: {value: 5.8e-05, source: "Water Linked, A50 dead-reckoning page: its IMU's yaw drifts 0.1-0.3 deg/min after gyro calibration; the middle, 0.2 deg/min = 5.8e-5 rad/s"}
  depth:
    rate_hz: {value: 20.0, source: "chosen: ArduSub reads the Bar30 at ~20 Hz at the MS5837's highest oversampling (conversion 18 ms)"}
    latency_s: {value: 0.02, source: "chosen: one conversion period of the MS5837 at OSR 8192 (18 ms data sheet, rounded up)"}
    noise_m: {value: 0.002, source: "data sheet: TE MS5837-30BA (the Bar30's sensor), resolution 0.2 mbar RMS at OSR 8192 = 20 Pa / (1025 kg/m^3 x 9.81 m/s^2) = 2.0 mm of sea water"}
  dvl:
    rate_hz: {value: 8.0, source: "Water Linked A50 range modes: ~15 Hz at 0.05-0.6 m falling to 2-4 Hz above 15 m (docs/sources.md, Sensors); chosen 8 Hz for the 5-8 m altitude of the scenarios above a seabed at 5 m"}
    latency_s: {value: 0.03, source: "chosen: the ping, its processing and the serial/ethernet report, a fraction of the 0.125 s ping period"}
    xyz: {value: [-0.1887, -0.0439, 0.0595], source: "the rig's DVL (the dvl ballast entry of the vehicle link above, FRD)"}
    beam_angle_rad: {value: 0.3927, source: "chosen: 22.5 deg beam tilt from the vertical, the A50's transducer layout (not in the gathered data sheet facts)"}
    noise_floor_mps: {value: 0.005, source: "chosen: the DAVE/WHOI DVL's beam-velocity noise 0.005 m/s (docs/sources.md, Sensors: other simulators' defaults)"}
    noise_fraction: {value: 0.01, source: "Blue Robotics forum 'DVL A50 accuracy': about 1% for the standard edition"}
    min_range_m: {value: 0.05, source: "Water Linked A50 data sheet: range 0.05-50 m"}
    max_range_m: {value: 50.0, source: "Water Linked A50 data sheet: range 0.05-50 m"}
    dropout_rate_per_s: {value: 0.01, source: "chosen: no bottom-lock loss statistics are published for the A50; one random loss per 100 s of lock (bubbles, fish, a soft or steep bottom), so that a 150 s run sees one or two; used only with the scenario key dvl_faults"}
    dropout_mean_s: {value: 2.0, source: "chosen: a loss lasts 2 s on average (16 pings at 8 Hz), exponentially distributed; used only with the scenario key dvl_faults"}
    spike_rate_per_s: {value: 0.05, source: "chosen: one outlier ping per 20 s (1 in 160 pings), a beam locked on a fish or the water column; used only with the scenario key dvl_faults"}
    spike_mps: {value: 0.5, source: "chosen: an outlier 0.5 m/s off the true velocity, along a random direction: 100 times the noise floor, 20 times the vehicle speed of the approach; used only with the scenario key dvl_faults"}
  position:
    rate_hz: {value: 1.0, source: "Water Linked UGPS: an acoustic position fix at about 1 Hz (docs/sources.md, Sensors)"}
    latency_s: {value: 0.3, source: "chosen: acoustic travel over tens of metres (~0.03 s) plus the topside box's solution and its report to the vehicle; no figure published"}
    sigma_m: {value: 0.25, source: "chosen: no UGPS G2 accuracy figure was found (docs/sources.md, Sensors); 0.25 m, about 1% of a 25 m slant range"}
  encoders:
    rate_hz: {value: 20.0, source: "chosen: the Reach Alpha 5's serial protocol polled for 5 joints' positions and velocities at 20 Hz"}
    latency_s: {value: 0.01, source: "chosen: one request-reply over the Alpha 5's RS-485 link"}
    resolution_rad: {value: 0.00153, source: "chosen: a 12-bit absolute encoder on the output side, 2 pi / 4096 rad"}
    velocity_noise_rad_s: {value: 0.002, source: "chosen: the Alpha 5 reports each joint's velocity from its drive in the same serial packets as the angles (Reach's ros2_control interface, Robotic-Decision-Making-Lab/reach reach_hardware/README.md: a velocity state interface per axis); no noise figure is published: 0.002 rad/s (0.1 deg/s), the drive's velocity from its motor-side encoder averaged over the 20 Hz report period, well below the 0.03 rad/s one 1.5 mrad encoder step makes over 0.05 s"}
    velocity_resolution_rad_s: {value: 1.4e-05, source: "chosen: a 12-bit motor-side encoder behind the 2253.54:1 gearbox (docs/sources.md, Reach Alpha 5) counted over the 0.05 s report period: 2 pi / 4096 / 2253.54 / 0.05 = 1.4e-5 rad/s"}
  wrench:
    rate_hz: {value: 50.0, source: "chosen: a wrist force sensor read at 50 Hz (the truth is interpolated between the 10 Hz control ticks)"}
    latency_s: {value: 0.01, source: "chosen: one read of the sensor's serial output"}
    force_noise_n: {value: 0.3, source: "chosen: 0.3 N per axis, a waterproof wrist load cell of ~200 N range at ~0.15% of full scale"}
    force_bias_n: {value: 2.0, source: "chosen: 2 N per axis, the drift of a sealed strain-gauge sensor with depth and temperature; removed by taring at the start of the approach"}
    cutoff_hz: {value: 20.0, source: "chosen: the sensor's own anti-alias low-pass at 20 Hz, below its 50 Hz rate"}
  navigation:
    gate_probability: {value: 0.999999, source: "chosen: a reading whose normalised innovation squared is beyond the chi-square quantile of 1 - 1e-6 is rejected (30.7 for a 3-dof DVL ping, fix or attitude, 23.9 for a depth): a false alarm in a million consistent readings, about 1.5% of 150 s runs with sensing (~15,000 readings through both filters); at 1 - 1e-4 (21.1) an attitude reading of the nominal stiff case came to 0.89 of the gate in 40 s. A 0.5 m/s DVL outlier or a fix 1.5 m off is far beyond it (docs/sensing.md)"}
    dvl_timeout_s: {value: 2.0, source: "chosen: 16 missed pings at 8 Hz; without the DVL the velocity is aided by the 1 Hz acoustic fixes only (0.25 m), and its error grows past the 1 cm/s the holding-still criterion needs within about a second (docs/sensing.md)"}
    max_position_std_m: {value: 0.5, source: "chosen: twice the acoustic fix sigma (0.25 m); the map estimate stays near 0.1 m while fixes arrive (docs/sensing.md)"}
  contact:
    kinematic_sigma_m: {value: 0.001, source: "chosen (no repeatability of the Reach Alpha 5 under load is published): 1 mm per axis at the tool point for the arm's calibration and its links bending under the push, beyond the encoders' resolution (taken as rounding noise, resolution / sqrt 12 per joint, through the arm's Jacobian; docs/sensing.md)"}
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
  hull: {value: {shape: box, center: [0.0, 0.0, 0.0], size: [0.412, 0.536, 0.27]}, source: "estimate: the box through the eight T200s' centres (von Benzon et al. 2022, J. Mar. Sci. Eng.; docs/sources.md, BlueROV2 Heavy: horizontal (+-0.156, +-0.111, 0.085) m, vertical (+-0.12, +-0.218, 0) m), widened by 0.05 m on every side for the thrusters' own half-width, symmetric in z; the frame's published outline is not among the sources"}
  defaults:
    value: {force_des: 20.0, dt: 5.0e-4, gains: {smc: {tangent_damping: 3.0}}}
    source: "ours (docs/scenario.md, Per-model defaults): 20 N is well inside what both strategies hold at the default goal (uvms feasible --model bluerov2-alpha5: decoupled 45 N, coupled 77 N; the 50 N default is above the decoupled's); a 0.5 ms physics step (the Alpha 5's wrist roll, 1e-4 kg m^2 with 0.2 N m s/rad drive friction, sits at the explicit RK4 step's stability edge at 1 ms and chatters, rippling the contact force at 5 Hz); the contact plane's tangential damping at 3 1/s instead of 1: the light rig has a lightly damped 0.88 Hz yaw/sway mode in contact that limit-cycles (15.6 cm p2p) once the vehicle's force lags by more than ~0.03 s, and its T200s lag 0.04 s; 3 1/s holds from a 2 Hz lag up and changes nothing without thrusters (tangential p2p 0.07 -> 0.08 mm, ripple 0.074 -> 0.078 N; docs/control.md)"
