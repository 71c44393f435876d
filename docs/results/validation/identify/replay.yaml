# replay parameters fitted by uvms identify (uvms replay --replay-config)
dt: 0.02
p_BM:
- -0.242569652425793
- 0.0944083819836586
- 0.033207228965061696
rpy_BM:
- 0.0
- 0.0
- 0.0
clock_offset: -0.00033335608303767514
joint_smoothing: 0.0001
velocity_window: 1.0
