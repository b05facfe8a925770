# Di Mario & Martinoli 2014, Sec. 4.8-4.9 (Fig. 12) in simulation-to-simulation form: the
# hybrid simulate-and-transfer approach. Table II parameters with 4 robots
# (configs/dimario_table2.yaml); "simulation" is the Khepera III profile as it is,
# "reality" the same robots with larger sensor noise (0.10 instead of 0.03), larger wheel
# slip (0.20 instead of 0.10) and a fixed per-sensor sensitivity spread (scale
# heterogeneity, s = 0.3): our stand-in for the reality gap, which the paper measures
# as a 16-24 % performance drop. Hybrid: 30 iterations in simulation, then the same pool
# goes on for 30 iterations in "reality" (transfer.iteration, batch engine); against 60
# iterations in "reality" alone. Also the pool learned in simulation, re-tested and
# tested in "reality" vs in simulation (Sec. 4.8). The paper ran one real-robot run of
# each; here 30 seeds. The final test (40 runs, PyBullet) is always in the run's last
# world.
name: dimario2014_handover
paper: Di Mario & Martinoli 2014, Sec. 4.8-4.9 (Fig. 12), simulation to simulation
description: >-
  Hybrid simulate-and-transfer (30 iterations in simulation, 30 in a noisier,
  heterogeneous "reality") vs 60 iterations in "reality" alone, and the pool learned in
  simulation tested in "reality" vs in simulation; Table II, 4 robots.
base: configs/dimario_table2.yaml
variants:
  hybrid: [learning.iterations=60, transfer.iteration=30, transfer.sensor_noise=0.1,
           transfer.wheel_slip=0.2, transfer.heterogeneity=scale, transfer.heterogeneity_sigma=0.3]
  reality_only: [learning.iterations=60, arena.sensor_noise=0.1, arena.wheel_slip=0.2,
                 arena.heterogeneity=scale, arena.heterogeneity_sigma=0.3]
  sim_pool_in_reality: [learning.iterations=30, transfer.iteration=30, transfer.sensor_noise=0.1,
                        transfer.wheel_slip=0.2, transfer.heterogeneity=scale,
                        transfer.heterogeneity_sigma=0.3]
  sim_only: [learning.iterations=30]
grid: {}
seeds: 30
chunk: 60
quick:
  set: [learning.eval_s=2.0, learning.final_eval_s=2.0, learning.final_runs=4,
        learning.pool_size=2, learning.pool_runs=1, optimiser.population=8]
  seeds: 3
claims:
  - {id: F12a, kind: bound, metric: transfer_drop, than: 0.0, expect: greater,
     text: "after the switch the swarm fitness decreases for about 10 iterations (previous bests re-evaluated)",
     select: {variant: hybrid}}
  - {id: F12b, kind: ranking, text: "the hybrid approach reaches a slightly higher final performance than reality alone",
     order: [{variant: hybrid}, {variant: reality_only}]}
  - {id: F12c, kind: compare, text: "after the transfer, learning in reality improves on the pool learned in simulation",
     a: {variant: hybrid}, b: {variant: sim_pool_in_reality}, expect: greater}
  - {id: S48, kind: compare, text: "controllers optimised in simulation perform worse in reality than in simulation",
     a: {variant: sim_pool_in_reality}, b: {variant: sim_only}, expect: less}
