# uvms sweep examples/sweep_stiffness.yaml --out out/sweep-stiffness
name: stiffness-vs-strategy
base: {goal: [2.0, 0.0, -2.0], force_des: 50.0, duration: 150.0}
grid:
  strategy: [coupled, decoupled]
  stiffness: [1.0e3, 1.0e4, 1.0e5]
random:
  samples: 2
  seed: 1
  parameters:
    mismatch.damping_scale: {uniform: [0.8, 1.2]}
