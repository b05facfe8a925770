# Pugh & Martinoli 2006 (configs/pugh2006_obstacle.yaml): obstacle avoidance by 20
# Khepera robots in a 2 x 2 m arena, one particle per robot, noise-resistant PSO with
# Pugh's rule and velocity form (Table 1), 100 iterations of ~60 s evaluations. Sec. 4
# (Fig. 5): the standard ring topology vs Model 1 (the 2 closest robots) vs Model 2 (all
# robots within r = 40 cm), plus a global neighbourhood; Sec. 5 (Fig. 6, Table 2): Model 2
# with r = 10, 20, 40, 80, 160 cm and the expected number of neighbours. 20 runs per
# bar, as the paper. The aggregation task of Sec. 6 is its own reproduction
# (pugh2006_aggregation).
name: pugh2006
paper: Pugh & Martinoli 2006, Sec. 4-5 (Fig. 5, Fig. 6, Table 2)
description: >-
  Obstacle avoidance with 20 robots: ring vs Model 1 (2 closest) vs Model 2 (radius 40 cm)
  vs global neighbourhoods, and Model 2 with communication ranges 10-160 cm.
base: configs/pugh2006_obstacle.yaml
variants:
  standard: [optimiser.neighbourhood=ring]
  model_1: [optimiser.neighbourhood=closest_k, learning.neighbourhood_k=2]
  global: [optimiser.neighbourhood=global]
  r_10: [optimiser.neighbourhood=radius, learning.neighbourhood_radius=0.1]
  r_20: [optimiser.neighbourhood=radius, learning.neighbourhood_radius=0.2]
  model_2: [optimiser.neighbourhood=radius, learning.neighbourhood_radius=0.4]
  r_80: [optimiser.neighbourhood=radius, learning.neighbourhood_radius=0.8]
  r_160: [optimiser.neighbourhood=radius, learning.neighbourhood_radius=1.6]
grid: {}
seeds: 20
chunk: 40
quick:
  set: [robots=4, optimiser.population=4, learning.iterations=3, learning.eval_s=2.0,
        learning.final_runs=2, learning.final_eval_s=2.0, learning.pool_runs=1]
  seeds: 3
claims:
  - {id: F5a, kind: ranking, text: "Model 1 (2 closest robots) slightly better than the standard ring",
     order: [{variant: model_1}, {variant: standard}]}
  - {id: F5b, kind: ranking, text: "Model 2 (r = 40 cm) slightly better than the standard ring",
     order: [{variant: model_2}, {variant: standard}]}
  - {id: F6a, kind: compare, text: "r = 10 cm: fairly poor performance (worse than 40 cm)",
     a: {variant: r_10}, b: {variant: model_2}, expect: less}
  - {id: F6b, kind: compare, text: "r = 160 cm: fairly poor performance (worse than 40 cm)",
     a: {variant: r_160}, b: {variant: model_2}, expect: less}
  - {id: F6c, kind: compare, text: "r = 40 cm and 80 cm both achieve very high fitness (no difference)",
     a: {variant: r_80}, b: {variant: model_2}, expect: equal}
  - {id: F6d, kind: compare, text: "even r = 20 cm achieves good fitness (better than 10 cm)",
     a: {variant: r_20}, b: {variant: r_10}, expect: greater}
  - {id: S5, kind: compare, text: "a global neighbourhood is detrimental (worse than Model 2)",
     a: {variant: global}, b: {variant: model_2}, expect: less}
  - {id: T2-10, kind: value, metric: mean_neighbours, published: 0.14,
     text: "Table 2: expected neighbours within r = 10 cm", select: {variant: r_10}}
  - {id: T2-20, kind: value, metric: mean_neighbours, published: 0.54,
     text: "Table 2: expected neighbours within r = 20 cm", select: {variant: r_20}}
  - {id: T2-40, kind: value, metric: mean_neighbours, published: 2.0,
     text: "Table 2: expected neighbours within r = 40 cm", select: {variant: model_2}}
  - {id: T2-80, kind: value, metric: mean_neighbours, published: 6.5,
     text: "Table 2: expected neighbours within r = 80 cm", select: {variant: r_80}}
  - {id: T2-160, kind: value, metric: mean_neighbours, published: 16,
     text: "Table 2: expected neighbours within r = 160 cm", select: {variant: r_160}}
