# uvms identify spec of docs/results/validation (docs/validation.md explains each choice)
parameters:
  cob_x:          {path: links.vehicle_frame.center_of_buoyancy.0, bounds: [-0.03, 0.04]}     # m, vehicle frame FRD
  cob_y:          {path: links.vehicle_frame.center_of_buoyancy.1, bounds: [-0.03, 0.03]}
  cob_z:          {path: links.vehicle_frame.center_of_buoyancy.2, bounds: [-0.08, 0.0]}
  volume:         {path: links.vehicle_frame.volume, bounds: [0.0128, 0.0136]}               # m^3: net buoyancy
  arm_volume:     {scale: "links.r5m_*.volume", bounds: [0.5, 2.0]}                         # the arm's buoyancy
  arm_drag:       {scale: "links.r5m_*.quadratic_damping", bounds: [0.1, 10.0]}              # the arm's drag
  heave_damping:  {scale: "links.vehicle_frame.[lq]*_damping.2", bounds: [0.1, 10.0]}      # Z_w and Z_ww together
  roll_damping:   {path: links.vehicle_frame.linear_damping.3, bounds: [0.0, 3.0]}          # K_p, N m s
  pitch_damping:  {path: links.vehicle_frame.linear_damping.4, bounds: [0.0, 3.0]}          # M_q, N m s
  added_inertia:  {scale: "links.vehicle_frame.added_mass.[34]", bounds: [0.1, 10.0]}       # K_pdot, M_qdot together
  mocap_x:        {path: replay.p_BM.0, bounds: [-0.3, 0.3]}                                # m, the mocap body's origin
  mocap_y:        {path: replay.p_BM.1, bounds: [-0.3, 0.3]}                                #    in the vehicle frame (FRD)
  mocap_z:        {path: replay.p_BM.2, bounds: [-0.3, 0.3]}
  clock_offset:   {path: replay.clock_offset, bounds: [-0.5, 0.5]}                          # s
weights: {roll_deg: 0.5, pitch_deg: 0.5, yaw_deg: 4.0, x_m: 0.5, y_m: 0.5, z_m: 0.05}
robust: true
residual_rate_hz: 10
folds: 4
max_iterations: 20
dt: 0.02
