# uvms identify spec: the tether's parameters only, the rest of the model at its committed fit
# (uvms identify DATA --model bluerov2-alpha5 --params tether.yaml --replay-config replay-tether.yaml)
parameters:
  tether_weight:  {path: replay.tether.weight, bounds: [-0.5, 1.0]}      # N/m, wet weight per metre
  tether_length:  {path: replay.tether.length, bounds: [0.5, 30.0]}      # m
  anchor_x:       {path: replay.tether.anchor.0, bounds: [-15.0, 15.0]}  # m, the fixed end, pool frame (NED)
  anchor_y:       {path: replay.tether.anchor.1, bounds: [-15.0, 15.0]}
  anchor_z:       {path: replay.tether.anchor.2, bounds: [-2.5, 1.0]}
weights: {roll_deg: 0.5, pitch_deg: 0.5, yaw_deg: 4.0, x_m: 0.5, y_m: 0.5, z_m: 0.05}
robust: true
residual_rate_hz: 10
folds: 5
max_iterations: 20
dt: 0.02
