# A smoke-sized sweep for the tests: 2 configurations x 3 seeds.
name: smoke_sweep
base: configs/smoke.yaml
set: [learning.iterations=2, learning.final_runs=3]
grid:
  optimiser.algorithm: [pso, pso_nr]
seeds: 3
