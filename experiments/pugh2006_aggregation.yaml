# Pugh & Martinoli 2006, Sec. 6 (configs/pugh2006_aggregation.yaml): learning aggregation
# with range-and-bearing sensing, 20 Khepera robots re-placed at random in a 2 x 2 m
# square before every 10 s evaluation, F(i) = robots in range / 20. Heterogeneous PSO
# and GA (100 iterations) vs their homogeneous versions HPSO and HGA (5 iterations: the
# same number of evaluative runs), and PSO with Model 1 and Model 2 (r = 40 cm)
# neighbourhoods; 20 runs per bar (Fig. 9). Batch engine (range and bearing and the
# re-placement before every evaluation as in the PyBullet arena); the final test of the
# selected controller in PyBullet.
name: pugh2006_aggregation
paper: Pugh & Martinoli 2006, Sec. 6 (Fig. 9, Fig. 10)
description: >-
  Aggregation with 20 robots: heterogeneous PSO / GA (100 iterations) vs homogeneous
  HPSO / HGA (group fitness, 5 iterations), and PSO with Model 1 / Model 2 neighbourhoods.
base: configs/pugh2006_aggregation.yaml
chunk: 60
variants:
  pso: [optimiser.algorithm=pso_nr]
  hpso: [optimiser.algorithm=pso_nr, optimiser.homogeneous=true, learning.iterations=5]
  ga: [optimiser.algorithm=ga_nr]
  hga: [optimiser.algorithm=ga_nr, optimiser.homogeneous=true, learning.iterations=5]
  model_1: [optimiser.algorithm=pso_nr, optimiser.neighbourhood=closest_k, learning.neighbourhood_k=2]
  model_2: [optimiser.algorithm=pso_nr, optimiser.neighbourhood=radius, learning.neighbourhood_radius=0.4]
grid: {}
seeds: 20
quick:
  set: [robots=4, optimiser.population=4, learning.iterations=2, learning.final_runs=2,
        learning.pool_runs=1]
  seeds: 2
claims:
  - {id: F9a, kind: compare, text: "heterogeneous PSO performs as well as homogeneous PSO on average",
     a: {variant: pso}, b: {variant: hpso}, expect: equal}
  - {id: F9b, kind: ranking, text: "GA: the heterogeneous algorithm slightly worse than the homogeneous one",
     order: [{variant: hga}, {variant: ga}]}
  - {id: F9c, kind: compare, text: "Model 1 comparable to the standard ring topology",
     a: {variant: model_1}, b: {variant: pso}, expect: equal}
  - {id: F9d, kind: compare, text: "Model 2 comparable to the standard ring topology",
     a: {variant: model_2}, b: {variant: pso}, expect: equal}
