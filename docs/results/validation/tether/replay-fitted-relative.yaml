# replay parameters fitted by uvms identify (uvms replay --replay-config)
dt: 0.02
p_BM:
- -0.24257
- 0.094408
- 0.033207
rpy_BM:
- 0.0
- 0.0
- 0.0
clock_offset: -0.000333
joint_smoothing: 0.0001
velocity_window: 1.0
tether:
  length: 17.468447614033476
  anchor:
  - 4.961039867220801
  - 14.998465858195425
  - 1.4999970252270372
  attach:
  - -0.29999999276074857
  - 0.0
  - -0.06
  anchor_relative: true
  weight: -0.0015123064863026537
  diameter: 0.0076
  cd_normal: 1.2
  cd_tangential: 0.01
  axial_stiffness: 100000.0
