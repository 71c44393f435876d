# uvms replay --replay-config: the rig's identified replay parameters (uvms.experiments.replay.RIG) and a tether
# (docs/validation.md, "The tether"): the BlueROV2's standard tether, Blue Robotics' Fathom ROV Tether R2
# (diameter 7.6 mm, 0.043 kg/m in air: wet weight in fresh water (0.043 - 997 pi 0.0038^2) 9.81 = -0.022 N/m,
# slightly buoyant); attached at the rear end cap of the electronics enclosure (an estimate from the
# BlueROV2's geometry: 0.2 m aft of and 0.06 m above the vehicle origin); its fixed end and length are not
# documented for the pool trials: starting values for the identification (tether.yaml), in the pool's frame
# (NED: the water's surface is about 1.3 m above the mocap's origin, where the baselines' vehicle stops rising)
dt: 0.02
p_BM: [-0.24257, 0.094408, 0.033207]
rpy_BM: [0.0, 0.0, 0.0]
clock_offset: -0.000333
joint_smoothing: 0.0001
velocity_window: 1.0
tether:
  length: 6.0
  anchor: [4.0, -3.0, -1.3]
  anchor_relative: false
  attach: [-0.2, 0.0, -0.06]
  weight: -0.022
  diameter: 0.0076
  cd_normal: 1.2
  cd_tangential: 0.01
  axial_stiffness: 100000.0
