# initial replay parameters of the identification in docs/results/validation (uvms identify --replay-config):
# the mocap body at the vehicle origin, no clock offset; the initial velocity from a quadratic fit of the
# first 1.0 s of mocap (0.25 and 0.5 s gave noisier starts: docs/validation.md)
dt: 0.02
p_BM: [0.0, 0.0, 0.0]
rpy_BM: [0.0, 0.0, 0.0]
clock_offset: 0.0
joint_smoothing: 0.0001
velocity_window: 1.0
