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
  length: 11.34973969473913
  anchor:
  - 1.5726013953023792
  - -0.2014378718569977
  - -0.5043925548608404
  attach:
  - -0.2
  - 0.0
  - -0.06
  anchor_relative: false
  weight: -0.000913777373909881
  diameter: 0.0076
  cd_normal: 1.2
  cd_tangential: 0.01
  axial_stiffness: 100000.0
