# Di Mario & Martinoli (Robotica 2014), Sec. 4.7, Fig. 9: limited-time adaptation (Table
# II: Np 24, Ni 30, t_e 20 s, N_re 1; configs/dimario_table2.yaml, the `nr` runs of
# experiments/dimario2014.yaml) against the full-time baseline (Table I, obstacle
# avoidance column: Np 100, Ni 50, t_e 150 s, N_re 1, w 0.8, pw = nw = 2, Vmax 20; about
# 417 h of evaluation on one robot), for 1, 2, 4 and 8 robots. The measure is the final
# test of the best solution (40 runs of 20 s, in PyBullet), as in Fig. 9. The paper's
# numbers are the relative drops (17 %, 17 %, 14 %, 9 %): each row tests ours,
# 1 - mean(limited) / mean(full_time), as equivalent to the published one within 5 points
# (margin ours; delta-method standard error, two one-sided t-tests). The paper averages
# 100 runs per bar, as does the committed folder; one full-time run is 1.5 M
# robot-seconds (the 320 full-time runs of its last growth took 42.5 min on 2 workers of
# a 2-core machine with the compiled batch engine).
name: dimario2014_fig9
paper: Di Mario & Martinoli 2014, Fig. 9 (section 4.7)
description: >-
  Limited-time (Table II) vs full-time (Table I) adaptation of noise-resistant PSO for
  1, 2, 4 and 8 robots: the relative drop of the final fitness.
base: configs/dimario_table2.yaml
variants:
  limited: []
  full_time: [optimiser.population=100, learning.iterations=50, learning.eval_s=150.0]
grid:
  robots: [1, 2, 4, 8]
lines: variant
seeds: 100
chunk: 100                # one batch per robot count: both arms together
quick:
  set: [learning.iterations=2, learning.final_runs=4, learning.eval_s=2.0, learning.final_eval_s=2.0,
        learning.pool_runs=1]
  grid: {robots: [2, 4]}
  seeds: 3
claims:
  - {id: F9-1, kind: drop, published: 0.17, margin: 0.05, source: "Sec. 4.7, Fig. 9",
     quote: "The mean fitness difference between full-time and limited-time adaptations is 17%, 17%, 14%, and 9% for one, two, four, and eight robots, respectively.",
     text: "1 robot: limited-time adaptation 17 % below full-time", a: {variant: limited, robots: 1}, b: {variant: full_time, robots: 1}}
  - {id: F9-2, kind: drop, published: 0.17, margin: 0.05, source: "Sec. 4.7, Fig. 9",
     quote: "The mean fitness difference between full-time and limited-time adaptations is 17%, 17%, 14%, and 9% for one, two, four, and eight robots, respectively.",
     text: "2 robots: limited-time adaptation 17 % below full-time", a: {variant: limited, robots: 2}, b: {variant: full_time, robots: 2}}
  - {id: F9-4, kind: drop, published: 0.14, margin: 0.05, source: "Sec. 4.7, Fig. 9",
     quote: "The mean fitness difference between full-time and limited-time adaptations is 17%, 17%, 14%, and 9% for one, two, four, and eight robots, respectively.",
     text: "4 robots: limited-time adaptation 14 % below full-time", a: {variant: limited, robots: 4}, b: {variant: full_time, robots: 4}}
  - {id: F9-8, kind: drop, published: 0.09, margin: 0.05, source: "Sec. 4.7, Fig. 9",
     quote: "The mean fitness difference between full-time and limited-time adaptations is 17%, 17%, 14%, and 9% for one, two, four, and eight robots, respectively.",
     text: "8 robots: limited-time adaptation 9 % below full-time", a: {variant: limited, robots: 8}, b: {variant: full_time, robots: 8}}
