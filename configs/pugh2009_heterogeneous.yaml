# Online parallel learning in heterogeneous swarms, Pugh & Martinoli 2009: e-puck robots
# (8 IR, D = 22, 5 cm range, 3 % sensor noise, 10 % wheel slip, 128 ms step) with a fixed
# per-sensor offset a ~ N(0, s); use heterogeneity: scale for m ~ N(1, s).
name: pugh2009_heterogeneous
paper: Pugh & Martinoli 2009
robots: 10
seed: 1
arena: {profile: epuck, side: 1.0, control_period: 0.128, heterogeneity: offset, heterogeneity_sigma: 0.1}
learning: {iterations: 50, eval_s: 30.0, final_runs: 40, final_eval_s: 30.0, fitness_sensing: original}
optimiser:
  algorithm: pso_nr
  population: 22
  w: 0.6
  pw: 2.0
  nw: 2.0
  vmax: 20.0
  neighbourhood: ring
