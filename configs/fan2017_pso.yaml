# Fan, Hu, Chu & Yang (WSC 2017), Sec. 4.1, Table 1 (NR = 10, CR = 0.8): distributed PSO
# vs BA vs GWO with a communication range. 10 Khepera III robots, CR = 0.8 m, 1.5 m arena,
# population 20 (2 per robot), 50 iterations. Fan's controller: 13 inputs (9 IR, 2 biases,
# previous wheel speeds), 2 hidden, 2 outputs, 30 weights. Fan gives no PSO coefficients,
# evaluation span or Vmax: w = 0.6, pw = nw = 2 (Pugh), t_e = 20 s and Vmax = 20 (Di Mario)
# are this project's choice. Table 1 reports the in-run best estimate (summary.json
# in_run_best); the final test of the re-test choice is reported next to it. Switch
# algorithm with --set optimiser.algorithm=ba or gwo (GWO's a: 2 -> 0 over the 50).
name: fan2017
paper: Fan et al. 2017, Sec. 4.1, Table 1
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
