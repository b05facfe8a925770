# Lecture W11 (Martinoli, "Distributed Intelligent Systems", after Di Mario et al., CEC
# 2014), "Benchmark 1": sphere and Rosenbrock in D = 24, normalised to [0, 1] by their
# maximum over the domain and minimised, with additive Gaussian noise N(0, sigma) or
# Bernoulli noise A * B(p). The functions engine runs the optimiser alone (no robots):
# scripts/sweep --engine functions. Budget as in the lecture's obstacle-avoidance
# slides: standard PSO with 24 particles and 500 iterations, i.e. 500 evaluations per
# particle; the noise-resistant variants get the same budget (pso_nr 250 iterations,
# PSO rep10 and PSO OCBA 50). PSO parameters of Di Mario 2014 Table I, benchmark column:
# w 0.6, pw = nw = 2.0, Vmax 5.12, positions in the domain [-5.12, 5.12]. 4 robots hold
# the 24 particles (6 each) on a ring.
name: lecture_noise
paper: Lecture W11 (Martinoli), noise-resistant PSO on benchmark functions
robots: 4
seed: 1
benchmark: {function: rosenbrock, dim: 24, sigma: 0.1, budget: 500}
optimiser:
  algorithm: pso
  population: 24
  w: 0.6
  pw: 2.0
  nw: 2.0
  vmax: 5.12
  init_low: -5.12
  init_high: 5.12
  neighbourhood: ring
  reevaluations: 1          # PSO pbest: 2 evaluations per particle per iteration
  rep_k: 10                 # PSO rep10
  ocba_n0: 2                # OCBA: n0 = 2, Delta = 4, 10 evaluations per particle per iteration
  ocba_delta: 4
  ocba_budget: 10
