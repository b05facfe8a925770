# Pugh & Martinoli 2009 (configs/pugh2009_heterogeneous.yaml): 20 e-puck robots, one
# population member each, 100 iterations of 240 steps, PSO (ring) and the noise-resistant
# GA of Table 1 with population-wide selection (Sec. 3.1: "GA uses elitism to select the
# best half of the population as the parent set": global exchange, not the ring); the
# robots are re-placed at random between fitness tests (arena.scatter_s). Performance
# (Figs. 3, 4, 6: final test of the best evolved controller on the heterogeneous robots)
# and the diversity of the population members (Figs. 8-11: Euclidean and entropic, of
# the particles' current positions and the GA's individuals, normalised by the first
# iteration's; computed from the robots' records, metrics pop_diversity_*) against the
# standard deviation s of a fixed per-sensor offset (v' = v + a, a ~ N(0, s)) and scaling
# (v' = m v, m ~ N(1, s)). The paper's levels are 0, 0.05, 0.1, 0.2 and 0.5 with 100 runs
# each; here 0, 0.05, 0.1, 0.2, 0.5 (offset) and 0.2, 0.5 (scaling), --seeds 100 for the
# paper's count. Pugh names no test: Welch's t-test. Margins (ours): 0.05 fitness, 0.15
# normalised diversity.
name: pugh2009
paper: Pugh & Martinoli 2009, Figs. 3, 4, 6, 8-11
description: >-
  PSO vs GA on 20 heterogeneous e-puck robots (sensor offset s = 0, 0.05, 0.1, 0.2, 0.5;
  sensor scaling s = 0.05, 0.1, 0.2, 0.5): final performance and diversity of the population
  members.
base: configs/pugh2009_heterogeneous.yaml
variants:
  homogeneous: [arena.heterogeneity=none, arena.heterogeneity_sigma=0.0]
  offset_0.05: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.05]
  offset_0.1: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.1]
  offset_0.2: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.2]
  offset_0.5: [arena.heterogeneity=offset, arena.heterogeneity_sigma=0.5]
  scale_0.05: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.05]
  scale_0.1: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.1]
  scale_0.2: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.2]
  scale_0.5: [arena.heterogeneity=scale, arena.heterogeneity_sigma=0.5]
grid:
  optimiser.algorithm: [pso_nr, ga_nr]
  optimiser.neighbourhood: [ring, global]
exclude:                  # PSO on the ring (Sec. 3.1), the GA population-wide
  - {optimiser.algorithm: pso_nr, optimiser.neighbourhood: global}
  - {optimiser.algorithm: ga_nr, optimiser.neighbourhood: ring}
lines: variant            # figures: a panel per algorithm, a box (line) per level
seeds: 10
chunk: 60
quick:
  set: [robots=4, optimiser.population=4, learning.iterations=3, learning.eval_s=2.0,
        learning.final_runs=2, learning.final_eval_s=2.0, learning.pool_runs=1, arena.scatter_s=2.0]
  seeds: 3
claims:
  - {id: F3, kind: compare, expect: greater, source: "Sec. 3.2, Fig. 3 left",
     quote: "As previously found, PSO is able to achieve superior performance, as GA occasionally produces poorer solutions.",
     text: "homogeneous swarm: PSO's best controllers better than GA's",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F4a-pso-0.05, kind: compare, expect: equal, margin: 0.05, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "PSO: an offset of s = 0.05 does not impact performance highly",
     a: {variant: offset_0.05, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F4a-pso-0.1, kind: compare, expect: equal, margin: 0.05, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "PSO: an offset of s = 0.1 does not impact performance highly",
     a: {variant: offset_0.1, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F4b-pso, kind: compare, expect: less, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "PSO: a significant decrease at s = 0.2",
     a: {variant: offset_0.2, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F4c-pso, kind: compare, expect: less, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "PSO: s = 0.5 yields quite poor performance (worse than 0.2)",
     a: {variant: offset_0.5, optimiser.algorithm: pso_nr}, b: {variant: offset_0.2, optimiser.algorithm: pso_nr}}
  - {id: F4a-ga-0.05, kind: compare, expect: equal, margin: 0.05, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "GA: an offset of s = 0.05 does not impact performance highly",
     a: {variant: offset_0.05, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F4a-ga-0.1, kind: compare, expect: equal, margin: 0.05, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "GA: an offset of s = 0.1 does not impact performance highly",
     a: {variant: offset_0.1, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F4b-ga, kind: compare, expect: less, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "GA: a significant decrease at s = 0.2",
     a: {variant: offset_0.2, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F4c-ga, kind: compare, expect: less, source: "Sec. 4.2, Fig. 4 left", quote: "While the performance is not highly impacted for a standard deviation of up to 0.1, a significant decrease can be seen at 0.2, and a standard deviation of 0.5 yields quite poor performance.",
     text: "GA: s = 0.5 yields quite poor performance (worse than 0.2)",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: offset_0.2, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F4d, kind: compare, expect: not_less, margin: 0.05, source: "Sec. 4.2, Fig. 4 left",
     quote: "The same trend can be seen in both GA and PSO, though it appears as though GA performs relatively better with large offsets.",
     text: "GA performs relatively better with large offsets (s = 0.5: not worse than PSO)",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: offset_0.5, optimiser.algorithm: pso_nr}}
  - {id: F6a-pso, kind: compare, expect: greater, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "PSO: scaling (s = 0.5) impacts performance less than offsets (s = 0.5)",
     a: {variant: scale_0.5, optimiser.algorithm: pso_nr}, b: {variant: offset_0.5, optimiser.algorithm: pso_nr}}
  - {id: F6b-pso, kind: compare, expect: less, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "PSO: an observable decrease with scaling s = 0.5",
     a: {variant: scale_0.5, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F6a-ga, kind: compare, expect: greater, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "GA: scaling (s = 0.5) impacts performance less than offsets (s = 0.5)",
     a: {variant: scale_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: offset_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F6b-ga, kind: compare, expect: less, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "GA: an observable decrease with scaling s = 0.5",
     a: {variant: scale_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F6a-pso-0.2, kind: compare, expect: greater, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "PSO: scaling (s = 0.2) impacts performance less than offsets (s = 0.2)",
     a: {variant: scale_0.2, optimiser.algorithm: pso_nr}, b: {variant: offset_0.2, optimiser.algorithm: pso_nr}}
  - {id: F6a-ga-0.2, kind: compare, expect: greater, source: "Sec. 5.2, Fig. 6 left", quote: "The performance here is impacted less than for the case of sensor offsets; good performance is maintained even for a scaling factor standard deviation of 0.5, though we do see an observable decrease here.",
     text: "GA: scaling (s = 0.2) impacts performance less than offsets (s = 0.2)",
     a: {variant: scale_0.2, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: offset_0.2, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F6c, kind: compare, expect: not_less, margin: 0.05, source: "Sec. 5.2, Fig. 6 left",
     quote: "We again see the same trend in both GA and PSO, and GA again performs relatively better with large scaling variations.",
     text: "GA performs relatively better with large scaling variations (s = 0.5: not worse than PSO)",
     a: {variant: scale_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: scale_0.5, optimiser.algorithm: pso_nr}}
  - {id: F8-euclidean, kind: compare, expect: greater, metric: pop_diversity_euclidean_final, source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: PSO keeps a higher euclidean diversity than GA (final, normalised)",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F8-euclidean-ga-early, kind: bound, metric: pop_diversity_euclidean_early, than: 1.0, expect: less,
     source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: GA's euclidean diversity drops quickly in the initial iterations",
     select: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F8-euclidean-pso-early, kind: bound, metric: pop_diversity_euclidean_early, than: 1.0, expect: greater,
     source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: PSO's euclidean diversity increases initially",
     select: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F8-entropic, kind: compare, expect: greater, metric: pop_diversity_entropic_final, source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: PSO keeps a higher entropic diversity than GA (final, normalised)",
     a: {variant: homogeneous, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F8-entropic-ga-early, kind: bound, metric: pop_diversity_entropic_early, than: 1.0, expect: less,
     source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: GA's entropic diversity drops quickly in the initial iterations",
     select: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F8-entropic-pso-early, kind: bound, metric: pop_diversity_entropic_early, than: 1.0, expect: greater,
     source: "Sec. 6.3, Fig. 8", quote: "For both metrics, the diversity in GA drops quickly in the initial iterations and maintains a stable lower value for the rest of the evolution. In contrast, the diversity of PSO actually *increases* initially and maintains a higher value.",
     text: "homogeneous: PSO's entropic diversity increases initially",
     select: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F9-ga, kind: bound, metric: pop_diversity_eu_minus_en_early, than: 0.0, expect: greater,
     source: "Sec. 6.3, Fig. 9",
     quote: "For GA, the initial diversity decrease is greater for Entropic diversity than Euclidean, indicating that individuals are simultaneously converging and forming clusters.",
     text: "homogeneous GA: normalised Euclidean minus entropic diversity above 0 early on",
     select: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F10, kind: compare, expect: equal, margin: 0.15, metric: pop_diversity_euclidean_final, source: "Sec. 6.3, Fig. 10",
     quote: "In the case of GA, sensor offset variation seems to have little impact on diversity, with much overlap between diversity measures for different standard deviations throughout the learning process.",
     text: "GA: sensor offsets (s = 0.5 vs 0) have little impact on the final Euclidean diversity",
     a: {variant: offset_0.5, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}, b: {variant: homogeneous, optimiser.algorithm: ga_nr, optimiser.neighbourhood: global}}
  - {id: F11a, kind: compare, expect: equal, margin: 0.15, metric: pop_diversity_euclidean_final, source: "Sec. 6.3, Fig. 11", quote: "For PSO, there is no significant change in diversity for low sensor offset variations; for higher variations, the diversity grows at the same pace initially but achieves higher values towards the end of the evolution.",
     text: "PSO: low offsets (s = 0.1 vs 0) leave the final Euclidean diversity unchanged",
     a: {variant: offset_0.1, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
  - {id: F11b, kind: compare, expect: greater, metric: pop_diversity_euclidean_final, source: "Sec. 6.3, Fig. 11", quote: "For PSO, there is no significant change in diversity for low sensor offset variations; for higher variations, the diversity grows at the same pace initially but achieves higher values towards the end of the evolution.",
     text: "PSO: with high offsets (s = 0.5 vs 0) the final Euclidean diversity is higher",
     a: {variant: offset_0.5, optimiser.algorithm: pso_nr}, b: {variant: homogeneous, optimiser.algorithm: pso_nr}}
