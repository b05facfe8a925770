# Calibration (issue 18): why Fan et al. 2017's NR trend is inverted here (Table 3: PSO
# and BA best at NR 10, GWO at 20; ours: every algorithm best at NR 4). Fan's PSO at CR 0.8
# (configs/fan2017_pso.yaml: 1.5 m arena, population 20, 50 iterations, t_e 20 s, our
# choice) for NR 4, 10, 20, as run and with one choice changed: a 3 m arena (a quarter of
# the density: does crowding cause the inversion?) and t_e 40 s (Fan gives no evaluation
# span), and with a robot's own particles kept out of each other's neighbourhood (Fan's
# population is 20 at every NR: 5 solutions per robot at NR 4, 1 at NR 20, and our robot's
# own particles are neighbours, so at NR 4 every particle has 4 close ones whatever the
# range). Measured by Fan's measure (best_estimate) and the final test. No claims: these
# are our hypotheses, not the paper's (docs/reproduction/README.md, Calibration).
name: calibration_fan2017
paper: Fan et al. 2017 set-up, one modelling choice at a time
description: >-
  Fan's PSO (CR 0.8) for NR 4, 10 and 20 as run, in a 3 m arena, with 40 s evaluations,
  and with a robot's own particles not each other's neighbours.
base: configs/fan2017_pso.yaml
variants:
  as_run: []
  arena_3m: [arena.side=3.0]
  eval_40s: [learning.eval_s=40.0]
  own_apart: [optimiser.own_particles_neighbours=false]
grid:
  robots: [4, 10, 20]
metric: best_estimate
also: [final_mean, first_mean, first_best]
lines: robots
seeds: 10
chunk: 100
quick:
  set: [learning.iterations=2, learning.final_runs=4, learning.pool_size=2, learning.pool_runs=1,
        learning.eval_s=2.0, learning.final_eval_s=2.0]
  seeds: 2
