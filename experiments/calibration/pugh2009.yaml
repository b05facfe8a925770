# Calibration (issue 18): which modelling choice moves our obstacle-avoidance levels, one
# at a time. Pugh & Martinoli 2009's homogeneous swarm (configs/pugh2009_heterogeneous.yaml
# without heterogeneity: 20 e-puck, 2 x 2 m, PSO on the ring, 100 iterations of 30.72 s,
# re-placed at random between fitness tests), and that set-up with one choice changed:
# arena size (crowding and walls), evaluation span (the final test keeps 30.72 s, except
# at 15.36 s, where a re-placement must come between two tests), wheel slip, IR noise, no
# re-placement, Di Mario's 3 s of random-speed pose randomisation instead of
# re-placement, and the robot profile's top speed and IR range (profiles/: the packaged
# e-puck with one value changed; paths relative to the repository, so run from its root).
# Measured: the first iteration's population mean and best (random
# controllers: first_mean, first_best), the final test (final_mean) and the convergence
# speed (iterations_to_80pct). No claims: the paper prints none of these
# levels (docs/reproduction/README.md, Calibration).
name: calibration_pugh2009
paper: Pugh & Martinoli 2009 set-up, one modelling choice at a time
description: >-
  The homogeneous Pugh 2009 swarm (PSO, ring) as published and with one modelling choice
  changed: arena side, evaluation span, wheel slip, IR noise, re-placement, random-speed
  randomisation, top speed, IR range.
base: configs/pugh2009_heterogeneous.yaml
set: [arena.heterogeneity=none, arena.heterogeneity_sigma=0.0]
variants:
  published: []
  arena_1m: [arena.side=1.0]
  arena_3m: [arena.side=3.0]
  eval_15s: [learning.eval_s=15.36, arena.scatter_s=15.36, learning.final_eval_s=15.36]
  eval_61s: [learning.eval_s=61.44, arena.scatter_s=61.44]
  no_slip: [arena.wheel_slip=0.0]
  no_ir_noise: [arena.sensor_noise=0.0]
  no_replacement: [arena.scatter_s=0.0]
  random_speed_3s: [learning.randomise_s=3.0, arena.scatter_s=0.0]     # instead of re-placement
  half_speed: [arena.profile=experiments/calibration/profiles/epuck_half_speed.yaml]
  ir_range_3cm: [arena.profile=experiments/calibration/profiles/epuck_ir_3cm.yaml]
  ir_range_8cm: [arena.profile=experiments/calibration/profiles/epuck_ir_8cm.yaml]
grid:
  optimiser.algorithm: [pso_nr]
also: [first_mean, first_best, iterations_to_80pct]
lines: variant
seeds: 8
chunk: 60
quick:
  set: [robots=4, optimiser.population=4, learning.iterations=3, learning.eval_s=2.0,
        learning.final_runs=2, learning.final_eval_s=2.0, learning.pool_runs=1, arena.scatter_s=2.0]
  seeds: 2
