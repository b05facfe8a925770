# Di Mario & Martinoli (Robotica 2014), Fig. 6 at Table II scale: does re-evaluating the
# personal bests (noise-resistant PSO) pay off against spending the same evaluation time
# on standard PSO with doubled iterations, doubled evaluation span or doubled population?
# Table II parameters (Np 24, Ni 30, t_e 20 s, N_re 1, w 0.8, pw = nw = 2, Vmax 20), 1, 2,
# 4 and 8 robots, 100 runs per bar as in the paper; the measure is the final test of the
# best solution (40 runs of 20 s, in PyBullet). The paper's Fig. 6 claims are from
# section 4.4; its numbers are only in the figure, so the claims are the significance
# statements of the text, by the paper's test (Mann-Whitney U, 5 %, Sec. 4.3); "no
# significant difference" by TOST within a margin of 0.03 (ours). Fig. 9 (limited-time
# vs the full-time arm of Table I, its drops of 17 %, 17 %, 14 %, 9 %) is
# experiments/dimario2014_fig9.yaml.
name: dimario2014
paper: Di Mario & Martinoli 2014, Fig. 6 (section 4.4) at Table II scale
description: >-
  Noise-resistant PSO (re-evaluations) vs standard PSO with the same evaluation time spent
  on doubled iterations, doubled evaluation span or doubled population, for 1, 2, 4 and 8
  robots (Table II budget).
base: configs/dimario_table2.yaml
variants:
  nr: [optimiser.algorithm=pso_nr, optimiser.reevaluations=1]
  doubled_iterations: [optimiser.algorithm=pso, learning.iterations=60]
  doubled_span: [optimiser.algorithm=pso, learning.eval_s=40.0]
  doubled_population: [optimiser.algorithm=pso, optimiser.population=48]
grid:
  robots: [1, 2, 4, 8]
lines: variant            # figures: one line per value, a panel per the rest
seeds: 100
chunk: 100                # one batch per robot count and variant: fewer, larger steps
quick:
  set: [learning.iterations=2, learning.final_runs=4, learning.eval_s=2.0, learning.final_eval_s=2.0]
  grid: {robots: [2, 4]}
  seeds: 3
claims:
  - {id: F6a, kind: compare, expect: less, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "In the single robot case, noise-resistant PSO performs significantly worse than standard PSO with doubled iterations and doubled population size.",
     text: "1 robot: noise-resistant PSO significantly worse than doubled iterations", a: {variant: nr, robots: 1}, b: {variant: doubled_iterations, robots: 1}}
  - {id: F6b, kind: compare, expect: less, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "In the single robot case, noise-resistant PSO performs significantly worse than standard PSO with doubled iterations and doubled population size.",
     text: "1 robot: noise-resistant PSO significantly worse than doubled population", a: {variant: nr, robots: 1}, b: {variant: doubled_population, robots: 1}}
  - {id: F6c, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "2 robots: no significant difference to doubled iterations", a: {variant: nr, robots: 2}, b: {variant: doubled_iterations, robots: 2}}
  - {id: F6d, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "2 robots: no significant difference to doubled population", a: {variant: nr, robots: 2}, b: {variant: doubled_population, robots: 2}}
  - {id: F6e, kind: compare, expect: greater, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "4 robots: noise-resistant PSO significantly better than doubled iterations", a: {variant: nr, robots: 4}, b: {variant: doubled_iterations, robots: 4}}
  - {id: F6f, kind: compare, expect: greater, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "4 robots: noise-resistant PSO significantly better than doubled population", a: {variant: nr, robots: 4}, b: {variant: doubled_population, robots: 4}}
  - {id: F6g, kind: compare, expect: greater, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "8 robots: noise-resistant PSO significantly better than doubled iterations", a: {variant: nr, robots: 8}, b: {variant: doubled_iterations, robots: 8}}
  - {id: F6h, kind: compare, expect: greater, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "However, as the number of robots is increased, the relative performance of noise-resistant PSO improves: for two robots there is no significant difference, and for four and eight robots noise-resistant PSO significantly outperforms standard PSO with doubled iterations and doubled population size.",
     text: "8 robots: noise-resistant PSO significantly better than doubled population", a: {variant: nr, robots: 8}, b: {variant: doubled_population, robots: 8}}
  - {id: F6i, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "1 robot: doubled population and doubled iterations do not differ", a: {variant: doubled_population, robots: 1}, b: {variant: doubled_iterations, robots: 1}}
  - {id: F6j, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "2 robots: doubled population and doubled iterations do not differ", a: {variant: doubled_population, robots: 2}, b: {variant: doubled_iterations, robots: 2}}
  - {id: F6k, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "4 robots: doubled population and doubled iterations do not differ", a: {variant: doubled_population, robots: 4}, b: {variant: doubled_iterations, robots: 4}}
  - {id: F6l, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "8 robots: doubled population and doubled iterations do not differ", a: {variant: doubled_population, robots: 8}, b: {variant: doubled_iterations, robots: 8}}
  - {id: F6m, kind: compare, expect: less, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "1 robot: doubled span significantly worse (than doubled iterations)", a: {variant: doubled_span, robots: 1}, b: {variant: doubled_iterations, robots: 1}}
  - {id: F6n, kind: compare, expect: less, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "2 robots: doubled span significantly worse (than doubled iterations)", a: {variant: doubled_span, robots: 2}, b: {variant: doubled_iterations, robots: 2}}
  - {id: F6o, kind: compare, expect: less, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "4 robots: doubled span significantly worse (than doubled iterations)", a: {variant: doubled_span, robots: 4}, b: {variant: doubled_iterations, robots: 4}}
  - {id: F6p, kind: compare, expect: equal, margin: 0.03, test: mwu, source: "Sec. 4.4, Fig. 6",
     quote: "It is worth noting that there is no significant difference between doubling population size and number of iterations for all number of robots, and that doubling the evaluation span performs significantly worse in all cases except for eight robots.",
     text: "8 robots: doubled span not significantly worse (than doubled iterations)", a: {variant: doubled_span, robots: 8}, b: {variant: doubled_iterations, robots: 8}}
