# A scenario for `uvms run --config examples/scenario.yaml`: the keys of ScenarioConfig
# (docs/scenario.md). A flag on the command line overrides its key, e.g. --stiffness 1e5.
strategy: decoupled
goal: [2.0, 0.0, -2.0]        # object centre, world NED, m
stiffness: 1.0e4              # Ke, N/m
force_des: 50.0               # N
duration: 150.0               # s
decomposition: reachable      # switch once the goal is reachable (no threshold)
current_W: [0.05, 0.0, 0.0]   # a 5 cm/s current from the south, m/s
thruster_lag: false
gains:
  smc:
    k: [100.0, 50.0, 130.0]   # the x axis twice Appendix B's (docs/control.md)
