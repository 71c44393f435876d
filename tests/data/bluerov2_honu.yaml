# A published vehicle carrying a published arm, each as its authors publish it:
#   * the BlueROV2 Heavy of HonuRobotics/bluerobotics_models (Apache-2.0), its xacro unchanged in
#     bluerov2_honu/ (README there: files, commits, licence), configured by bluerov2_honu/heavy_config.yaml
#     (ours: the Heavy variant and one exploreHD camera);
#   * the Oberon 7 arm of the UUV Simulator (Apache-2.0, oberon7/), attached under the hull.
# Neither description has its meshes here: the tests lay stand-ins (package_paths are theirs).
# What URDFs do not have is added here, each value with its source:
#   * the vehicle (base_link, the root: its eight thrusters are merged into it, locked below):
#     `uvms model-init` leaves a vehicle's values to fill; they are filled from von Benzon et al.
#     2022, Table A1 (BlueROV2 Heavy, ../shared/reference/BLUEROV2-ALPHA5.md) and, for the
#     displaced volume and centre of buoyancy, from the description's own buoyancy design;
#   * the arm links: `uvms model-init` run on the Oberon 7's primitive collision shapes (the
#     published file with its mesh geometries removed, their files not being published with it),
#     rho = 1025; its base and fingers have mesh geometry only, so no water (no entry).
# The description's base_link has ROS axes (REP 103, FLU: x forward, y left, z up): root_frame FLU
# puts uvms's FRD vehicle frame, base_link_frd, above it. Values keyed by base_link are in
# base_link's own axes, as the description gives them.
name: bluerov2-heavy-oberon7
urdf: bluerov2_honu/bluerov2_description/urdf/bluerov2.urdf.xacro
root_frame: FLU
# xacro reads a relative config_file relative to the xacro file that loads it (xacro's rule)
xacro_args: {config_file: ../../heavy_config.yaml}
attach:
  # under the front of the hull (bottom at z = -0.127 m of the 0.254 m high frame), the arm's base
  # z axis pointing down: ours, a plausible mount
  - {urdf: oberon7/model.urdf, parent: base_link, xyz: [0.2, 0.0, -0.13], rpy: [3.14159265358979, 0.0, 0.0], prefix: arm_}
# the propellers' spin is no part of the rigid-body model (their thrust is the actuation below);
# the gripper is kept half open (its limits are 0 .. 1.047 rad)
locked_joints: {thruster1_joint: 0.0, thruster2_joint: 0.0, thruster3_joint: 0.0, thruster4_joint: 0.0, thruster5_joint: 0.0, thruster6_joint: 0.0, thruster7_joint: 0.0, thruster8_joint: 0.0, arm_/finger_left_joint: 0.5, arm_/finger_right_joint: 0.5}
end_effector_frame: arm_/end_effector
environment:
  gravity: {value: 9.81, source: "standard gravity"}
  water_density: {value: 1025.0, source: "sea water, the description's own water_density (bluerov2.urdf.xacro)"}
  current_W: {value: [0.0, 0.0, 0.0], source: "still water"}
links:
  base_link:
    volume: {value: 0.0152054, source: "the description's buoyancy design (bluerov2.urdf.xacro): rho V = total mass x (1 + 0.0002), total 12.75 + 8 x 0.344 + 0.08 (camera) = 15.582 kg, rho 1025: its collision box 0.457 x 0.575 x 0.0578632 m"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.06], source: "the description's buoyancy_cob_z (its collision box centre), base_link axes (FLU: 6 cm above the origin)"}
    hydro_frame: {value: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}, source: "base_link (the published coefficients are about the body axes; a diagonal is the same in FLU and FRD)"}
    added_mass: {value: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222], source: "von Benzon et al. 2022, Table A1, BlueROV2 Heavy (../shared/reference/BLUEROV2-ALPHA5.md)"}
    linear_damping: {value: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0], source: "von Benzon et al. 2022, Table A1, BlueROV2 Heavy"}
    quadratic_damping: {value: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5], source: "von Benzon et al. 2022, Table A1, BlueROV2 Heavy"}
    lift: {value: {coefficient: 0.0, center_of_pressure: [0.0, 0.0, 0.0]}, source: "none published (a bluff open frame, no lifting body)"}
  arm_/shoulder_link:
    volume: {value: 0.00349986, source: "model-init (above): estimated from geometry: pi r^2 L (cylinder)"}
    center_of_buoyancy: {value: [0.03967, 0.005441, 0.017383], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.03967, 0.005441, 0.017383], "rpy": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: the cylinder's own frame"}
    added_mass: {value: [3.58736, 3.58736, 0.593953, 0.0171658, 0.0171658, 0.0], source: "model-init (above): estimated from geometry: strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [20.0966, 20.0966, 7.48529, 0.00864133, 0.00864133, 0.0], source: "model-init (above): estimated from geometry: 1/2 rho C_D A: across 2 r L with C_D = 1.2, along pi r^2 with C_D = 1.0; rotation by strips rho C_D 2r L^4 / 64"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
  arm_/upper_arm:
    volume: {value: 0.009753, source: "model-init (above): estimated from geometry: pi r^2 L (cylinder)"}
    center_of_buoyancy: {value: [0.312501, 0.017478, -2e-06], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.312501, 0.017478, -2e-06], "rpy": [0.0, 1.5708, 0.0]}, source: "model-init (above): estimated from geometry: the cylinder's own frame"}
    added_mass: {value: [9.99682, 9.99682, 0.482552, 0.316944, 0.316944, 0.0], source: "model-init (above): estimated from geometry: strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [53.8238, 53.8238, 8.10366, 0.394709, 0.394709, 0.0], source: "model-init (above): estimated from geometry: 1/2 rho C_D A: across 2 r L with C_D = 1.2, along pi r^2 with C_D = 1.0; rotation by strips rho C_D 2r L^4 / 64"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
  arm_/elbow_link:
    volume: {value: 0.00463625, source: "model-init (above): estimated from geometry: pi r^2 L (cylinder)"}
    center_of_buoyancy: {value: [0.125269, -0.074675, 0.0], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.125269, -0.074675, 0.0], "rpy": [0.0, 1.5708, 1.5708]}, source: "model-init (above): estimated from geometry: the cylinder's own frame"}
    added_mass: {value: [4.75215, 4.75215, 0.90014, 0.0238313, 0.0238313, 0.0], source: "model-init (above): estimated from geometry: strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [23.4031, 23.4031, 9.68594, 0.0107964, 0.0107964, 0.0], source: "model-init (above): estimated from geometry: 1/2 rho C_D A: across 2 r L with C_D = 1.2, along pi r^2 with C_D = 1.0; rotation by strips rho C_D 2r L^4 / 64"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
  arm_/forearm:
    volume: {value: 0.00603223, source: "model-init (above): estimated from geometry: pi r^2 L (cylinder)"}
    center_of_buoyancy: {value: [0.0, 0.0, 0.157979], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.0, 0.0, 0.157979], "rpy": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: the cylinder's own frame"}
    added_mass: {value: [6.18303, 6.18303, 0.758875, 0.0577645, 0.0577645, 0.0], source: "model-init (above): estimated from geometry: strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [31.1874, 31.1874, 9.23317, 0.036584, 0.036584, 0.0], source: "model-init (above): estimated from geometry: 1/2 rho C_D A: across 2 r L with C_D = 1.2, along pi r^2 with C_D = 1.0; rotation by strips rho C_D 2r L^4 / 64"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
  arm_/wrist_link:
    volume: {value: 0.00292631, source: "model-init (above): estimated from geometry: pi r^2 L (cylinder)"}
    center_of_buoyancy: {value: [0.104016, 0.003308, -2.7e-05], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.104016, 0.003308, -2.7e-05], "rpy": [0.0, 1.5708, 0.0]}, source: "model-init (above): estimated from geometry: the cylinder's own frame"}
    added_mass: {value: [2.99947, 2.99947, 0.52551, 0.0120105, 0.0120105, 0.0], source: "model-init (above): estimated from geometry: strip theory: rho pi r^2 L across the axis, rho pi r^2 L^3 / 12 about a transverse axis, 0 about its own; along it the prolate spheroid of semi-axes L/2, r, r (Lamb)"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [17.5758, 17.5758, 6.84173, 0.00578509, 0.00578509, 0.0], source: "model-init (above): estimated from geometry: 1/2 rho C_D A: across 2 r L with C_D = 1.2, along pi r^2 with C_D = 1.0; rotation by strips rho C_D 2r L^4 / 64"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
  arm_/end_effector:
    volume: {value: 0.000997579, source: "model-init (above): estimated from geometry: a b c (box)"}
    center_of_buoyancy: {value: [0.024426, 0.0, -1.4e-05], source: "model-init (above): estimated from geometry: centroid of the displaced volume, link frame"}
    hydro_frame: {value: {"xyz": [0.024426, -0.0, -1.4e-05], "rpy": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: the box's own frame"}
    added_mass: {value: [0.859818, 0.372426, 0.390259, 8.03253e-07, 0.000193073, 0.000221851], source: "model-init (above): estimated from geometry: ellipsoid of the box's volume and proportions (semi-axes (6/pi)^(1/3) a/2, b/2, c/2), Lamb's coefficients"}
    linear_damping: {value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], source: "model-init (above): estimated from geometry: none (skin friction neglected); identify it"}
    quadratic_damping: {value: [7.22254, 4.57154, 4.69669, 0.000702483, 0.000271978, 0.000297919], source: "model-init (above): estimated from geometry: 1/2 rho C_D A per face (C_D = 1.05, a block face on); rotation rho C_D w l^4 / 64 per face pair"}
    lift: {value: {"coefficient": 0.0, "center_of_pressure": [0.0, 0.0, 0.0]}, source: "model-init (above): estimated from geometry: none (a first estimate has no lift)"}
actuation:
  vehicle_force_limits: {value: [85.97, 85.97, 121.6, 26.51, 14.59, 22.96], source: "the BlueROV2 Heavy's eight T200s at 30.4 N each, as for the built-in bluerov2-alpha5 (src/uvms/model/data/bluerov2_alpha5.yaml): X = Y = 4 x 0.707 x 30.4, Z = 4 x 30.4, K = 4 x 0.218 x 30.4, M = 4 x 0.12 x 30.4, N = 4 x 0.1888 x 30.4 (N, N m)"}
  joint_friction: {value: {}, source: "none published for the Oberon 7"}
  joint_stop_stiffness: {value: 2000.0, source: "uvms default, as model-init writes it"}
  joint_stop_damping: {value: 2.0, source: "uvms default, as model-init writes it"}
  speed_governor_time_constant: {value: 0.005, source: "uvms default, as model-init writes it"}
scenario:
  hull: {value: {shape: box, center: [0.0, 0.0, 0.0], size: [0.457, 0.575, 0.254]}, source: "the description: the Heavy's footprint 0.457 x 0.575 m and the frame's 0.254 m height (its comments), about the vehicle frame"}
