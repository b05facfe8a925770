# Pugh & Martinoli 2009 (configs/pugh2009_heterogeneous.yaml): 20 e-puck robots, one
# population member each, 100 iterations of 240 steps, PSO and the noise-resistant GA of
# Table 1; performance (Figs. 3, 4, 6: final test of the best evolved controller on the
# heterogeneous robots) and the diversity of the population (Figs. 8, 10, 11: Euclidean
# and entropic, normalised by the first iteration's) against the standard deviation s of
# a fixed per-sensor offset (v' = v + a, a ~ N(0, s)) and scaling (v' = m v, m ~ N(1,
# s)). The paper's levels are 0, 0.05, 0.1, 0.2 and 0.5 with 100 runs each; here 0, 0.1,
# 0.2, 0.5 (offset) and 0.2, 0.5 (scaling) with 10 runs each, so that the sweep fits in
# about an hour on 2 cores (--seeds 100 for the paper's count). Diversity here is of the
# swarm's personal bests (what the robots share), not of the current positions.
name: pugh2009
paper: Pugh & Martinoli 2009, Figs. 3, 4, 6, 8, 10, 11
description: >-
  PSO vs GA on 20 heterogeneous e-puck robots (sensor offset s = 0, 0.1, 0.2, 0.5;
  sensor scaling s = 0.2, 0.5): final performance and population diversity.
base: configs/pugh2009_heterogeneous.yaml
variants:
  homogeneous: [arena.heterogeneity=none, arena.heterogeneity_sigma=0.0]
  offset_0.1: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.1]
  offset_0.2: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.2]
  offset_0.5: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.5]
  scale_0.2: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.2]
  scale_0.5: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.5]
grid:
  optimiser.algorithm: [pso_nr, ga_nr]
lines: variant            # figures: a panel per algorithm, a box (line) per level
seeds: 10
chunk: 60
quick:
  set: [robots=4, optimiser.population=4, learning.iterations=3, learning.eval_s=2.0,
        learning.final_runs=2, learning.final_eval_s=2.0, learning.pool_runs=1]
  seeds: 3
claims:
  - {id: F3, kind: compare, text: "homogeneous swarm: PSO's best controllers better than GA's",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: greater}
  - {id: F4a-pso, kind: compare, text: "PSO: an offset of s = 0.1 does not affect performance much",
     a: {variant: offset_0.1, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}, expect: equal}
  - {id: F4a-ga, kind: compare, text: "GA: an offset of s = 0.1 does not affect performance much",
     a: {variant: offset_0.1, optimiser.algorithm: ga_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: equal}
  - {id: F4b-pso, kind: compare, text: "PSO: a significant decrease at s = 0.2",
     a: {variant: offset_0.2, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}, expect: less}
  - {id: F4b-ga, kind: compare, text: "GA: a significant decrease at s = 0.2",
     a: {variant: offset_0.2, optimiser.algorithm: ga_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: less}
  - {id: F4c-pso, kind: compare, text: "PSO: s = 0.5 yields quite poor performance (worse than 0.2)",
     a: {variant: offset_0.5, optimiser.algorithm: pso_nr}, b: {variant: offset_0.2, optimiser.algorithm: pso_nr}, expect: less}
  - {id: F4c-ga, kind: compare, text: "GA: s = 0.5 yields quite poor performance (worse than 0.2)",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr}, b: {variant: offset_0.2, optimiser.algorithm: ga_nr}, expect: less}
  - {id: F4d, kind: compare, text: "GA performs relatively better with large offsets (s = 0.5: not worse than PSO)",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr}, b: {variant: offset_0.5, optimiser.algorithm: pso_nr}, expect: not_less}
  - {id: F6a-pso, kind: compare, text: "PSO: scaling (s = 0.5) impacts performance less than offsets (s = 0.5)",
     a: {variant: scale_0.5, optimiser.algorithm: pso_nr}, b: {variant: offset_0.5, optimiser.algorithm: pso_nr}, expect: greater}
  - {id: F6a-ga, kind: compare, text: "GA: scaling (s = 0.5) impacts performance less than offsets (s = 0.5)",
     a: {variant: scale_0.5, optimiser.algorithm: ga_nr}, b: {variant: offset_0.5, optimiser.algorithm: ga_nr}, expect: greater}
  - {id: F6b-pso, kind: compare, text: "PSO: an observable decrease with scaling s = 0.5",
     a: {variant: scale_0.5, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}, expect: less}
  - {id: F7-pso, kind: compare, text: "PSO: only very minor differences with scaling s = 0.2",
     a: {variant: scale_0.2, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}, expect: equal}
  - {id: F8a, kind: compare, metric: diversity_euclidean_final, text: "homogeneous: PSO keeps a higher Euclidean diversity than GA",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: greater}
  - {id: F8b, kind: compare, metric: diversity_entropic_final, text: "homogeneous: PSO keeps a higher entropic diversity than GA",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: greater}
  - {id: F8c, kind: bound, metric: diversity_euclidean_early, than: 1.0, expect: less,
     text: "homogeneous: GA's Euclidean diversity drops quickly in the first iterations",
     select: {variant: homogeneous, optimiser.algorithm: ga_nr}}
  - {id: F8d, kind: bound, metric: diversity_euclidean_early, than: 1.0, expect: greater,
     text: "homogeneous: PSO's Euclidean diversity increases initially",
     select: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F8e, kind: bound, metric: diversity_entropic_early, than: 1.0, expect: less,
     text: "homogeneous: GA's entropic diversity drops quickly in the first iterations",
     select: {variant: homogeneous, optimiser.algorithm: ga_nr}}
  - {id: F8f, kind: bound, metric: diversity_entropic_early, than: 1.0, expect: greater,
     text: "homogeneous: PSO's entropic diversity increases initially",
     select: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F10, kind: compare, metric: diversity_euclidean_final, text: "GA: sensor offsets have little impact on diversity (s = 0.5 vs 0)",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr}, expect: equal}
  - {id: F11, kind: compare, metric: diversity_euclidean_final, text: "PSO: with high offsets the diversity reaches higher values (s = 0.5 vs 0)",
     a: {variant: offset_0.5, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}, expect: greater}
