# Fan, Hu, Chu & Yang (WSC 2017): distributed PSO vs BA vs GWO with a communication range.
# NR = 10 robots, CR = 0.8 m, 1.5 m arena, population 20 (2 per robot), 50 iterations.
# Fan's controller: 13 inputs (9 IR, 2 biases, previous wheel speeds), 2 hidden, 2 outputs,
# 30 weights. Switch algorithm with --set optimiser.algorithm=ba or gwo.
name: fan2017
paper: Fan et al. 2017, Table 1
robots: 10
seed: 1
arena: {profile: khepera3, side: 1.5}
controller: {kind: fan2017}
learning: {iterations: 50, eval_s: 20.0, final_runs: 40, final_eval_s: 20.0, neighbourhood_radius: 0.8}
optimiser:
  algorithm: pso
  population: 20
  w: 0.6
  pw: 2.0
  nw: 2.0
  vmax: 20.0
  neighbourhood: radius
