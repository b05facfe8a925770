# Fan, Hu, Chu & Yang (WSC 2017): distributed PSO vs Bat Algorithm vs Grey Wolf Optimizer
# with a communication range. 1.5 m arena, population 20, 50 iterations, 30 runs, Fan's
# 30-weight network (configs/fan2017_pso.yaml); NR (robots) x CR (communication range =
# the radius neighbourhood) x algorithm. The measure of Tables 1-4 is "the best fitness
# obtained at each run", i.e. the in-run best estimate (metric best_estimate); the final
# test of the re-tested choice is in the report beside it. Table 1: NR = 10, CR = 0.8.
# Table 2: the t-test ranking per (NR, CR) with Fan's symbols (see scripts/reproduce).
name: fan2017
paper: Fan et al. 2017, Table 1 and Table 2
description: >-
  PSO vs BA vs GWO for NR in {4, 10, 20} robots and CR in {0.3, 0.8, 1.5} m, 30 runs each,
  measured by the best fitness found in each run (Fan's measure).
base: configs/fan2017_pso.yaml
grid:
  optimiser.algorithm: [pso, ba, gwo]
  robots: [4, 10, 20]
  learning.neighbourhood_radius: [0.3, 0.8, 1.5]
lines: optimiser.algorithm            # figures: one line per value, a panel per the rest
seeds: 30
chunk: 100
quick:
  set: [learning.iterations=2, learning.final_runs=4, learning.pool_size=2, learning.pool_runs=1, learning.eval_s=2.0, learning.final_eval_s=2.0]
  grid: {robots: [4], learning.neighbourhood_radius: [0.8]}
  seeds: 3
claims:
  - {id: T1-pso, kind: value, metric: best_estimate, published: 0.8037,
     text: "Table 1 (NR 10, CR 0.8): mean best fitness of PSO", select: {optimiser.algorithm: pso, robots: 10, learning.neighbourhood_radius: 0.8}}
  - {id: T1-ba, kind: value, metric: best_estimate, published: 0.7579,
     text: "Table 1 (NR 10, CR 0.8): mean best fitness of BA", select: {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 0.8}}
  - {id: T1-gwo, kind: value, metric: best_estimate, published: 0.6212,
     text: "Table 1 (NR 10, CR 0.8): mean best fitness of GWO", select: {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 0.8}}
  - {id: T1-rank, kind: ranking, metric: best_estimate, text: "Table 1: PSO performs the best, BA better than GWO",
     order: [{optimiser.algorithm: pso, robots: 10, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 0.8}]}
  - {id: T1-ttest, kind: compare, metric: best_estimate, expect: greater, text: "t-test: BA significantly outperforms GWO (NR 10, CR 0.8)",
     a: {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 0.8}, b: {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 0.8}}
  - {id: T2-4-0.3, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 4, CR 0.3",
     symbols: ['>>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 4, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: ba, robots: 4, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: gwo, robots: 4, learning.neighbourhood_radius: 0.3}]}
  - {id: T2-4-0.8, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 4, CR 0.8",
     symbols: ['>>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 4, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: ba, robots: 4, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: gwo, robots: 4, learning.neighbourhood_radius: 0.8}]}
  - {id: T2-4-1.5, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 4, CR 1.5",
     symbols: ['>>', '>>', '>'],
     order: [{optimiser.algorithm: pso, robots: 4, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: ba, robots: 4, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: gwo, robots: 4, learning.neighbourhood_radius: 1.5}]}
  - {id: T2-10-0.3, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 10, CR 0.3",
     symbols: ['>>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 10, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 0.3}]}
  - {id: T2-10-0.8, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 10, CR 0.8",
     symbols: ['>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 10, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 0.8}]}
  - {id: T2-10-1.5, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 10, CR 1.5",
     symbols: ['>>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 10, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: ba, robots: 10, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: gwo, robots: 10, learning.neighbourhood_radius: 1.5}]}
  - {id: T2-20-0.3, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 20, CR 0.3",
     symbols: ['>>', '>>', '>>'],
     order: [{optimiser.algorithm: pso, robots: 20, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: ba, robots: 20, learning.neighbourhood_radius: 0.3}, {optimiser.algorithm: gwo, robots: 20, learning.neighbourhood_radius: 0.3}]}
  - {id: T2-20-0.8, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 20, CR 0.8",
     symbols: ['>', '>>', '>'],
     order: [{optimiser.algorithm: pso, robots: 20, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: gwo, robots: 20, learning.neighbourhood_radius: 0.8}, {optimiser.algorithm: ba, robots: 20, learning.neighbourhood_radius: 0.8}]}
  - {id: T2-20-1.5, kind: fan_ranking, metric: best_estimate, text: "Table 2, NR 20, CR 1.5",
     symbols: ['=', '>', '>'],
     order: [{optimiser.algorithm: gwo, robots: 20, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: pso, robots: 20, learning.neighbourhood_radius: 1.5}, {optimiser.algorithm: ba, robots: 20, learning.neighbourhood_radius: 1.5}]}
