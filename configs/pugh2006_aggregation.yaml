# Pugh & Martinoli (AAMAS 2006), Sec. 6, Fig. 9 (PSO bar) and Fig. 10: learning
# aggregation. 20 Khepera robots sense the others within 80 cm by range and bearing (10 %
# range noise, 0.1 rad bearing noise, no occlusions); the recurrent net gets the centre of
# mass (x forward, y left, m) of the sensed robots as two more inputs: 26 weights. F(i) =
# robots within range of i / 20, measured at the end of a 10 s evaluation. Noise-resistant
# PSO with ring topology and "the same parameters used previously" (Table 1, Pugh's rule
# and velocity form), 100 iterations. Group variant (HPSO, group fitness Fg = mean F(i)):
# --set optimiser.homogeneous=true --set learning.iterations=5 (the paper's 5 iterations);
# Model 1/2: --set optimiser.neighbourhood=closest_k / radius (r = 0.4 m). "At each
# evaluative run, the Kheperas are distributed randomly in a 2m x 2m square": the arena
# re-places all robots every 10 s (arena.scatter_s) and every evaluation starts on such a
# re-placement, so no random-speed randomisation. Deviation: the paper's arena is
# unbounded around that square; here the square is walled.
name: pugh2006_aggregation
paper: Pugh & Martinoli 2006, Sec. 6 (Fig. 9, Fig. 10)
robots: 20
seed: 1
arena: {profile: khepera, side: 2.0, control_period: 0.128, scatter_s: 10.0}
controller: {kind: aggregation}
learning: {task: aggregation, iterations: 100, eval_s: 10.0, randomise_s: 0.0, final_runs: 40,
           final_eval_s: 10.0, neighbourhood_radius: 0.4}
optimiser:
  algorithm: pso_nr
  population: 20
  w: 0.6
  pw: 2.0
  nw: 2.0
  vmax: 20.0
  init_low: -20.0
  init_high: 20.0
  neighbourhood: ring
  pugh_rule: true
  velocity_form: pugh
