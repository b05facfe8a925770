"""Noise resistance at equal evaluation budget (small, fast version of scripts/bench_noise.py).

Set-up: sphere D = 5 normalised (lecture W11), Np = 10 on 2 robots, global
neighbourhood, w = 0.6, pw = nw = 2, Vmax = 5.12, domain [-5.12, 5.12], 150
evaluations per particle (pso 150 iterations, pso_nr 75, pso_ocba 37 with
n0 = 2, Delta = 2, 4 evaluations per particle per iteration). Statistic: median
over 21 seeds of the true value of the final best, i.e. of the solution each
algorithm returns (its personal best of highest estimated fitness); lower is
better. Seeds are NOISE_SEED0 .. NOISE_SEED0 + 20 (environment, default 0), so
the robustness can be re-checked with other seeds.

Measured findings (see also scripts/bench_noise.py, D = 24, Np = 24, ring):

* pso_ocba beats pso under Gaussian noise sigma = 0.1 (median ratio 0.46, 0.89,
  0.67, 0.62 for NOISE_SEED0 = 0, 100, 200, 300; asserted without margin).
* pso_nr and pso_ocba over-estimate their returned best far less than pso.
* Negative Bernoulli amplitudes hurt pso far more than positive ones.
* pso_nr does NOT beat pso in true value: with the published rule (a new
  position's single sample replaces the personal best if it beats the personal
  best's aggregated mean) the personal bests random-walk ("random drops" of the
  lecture's PSO-pbest slide). This was checked against an independent
  vectorised implementation, at D = 5 and D = 24, Np = 24 and 100, ring and
  global, 50 to 1000 evaluations per particle: pso_nr is never robustly better
  at sigma >= 0.05. At this size it is a coin flip, so it is not asserted; what
  the papers claim and these tests check is the over-estimation of the best.
* Rare lucky outliers (Bernoulli p = 0.01, amplitude 0.5): pso returns one of
  them as its best (median over-estimation 0.5); choosing the returned best by
  5 re-tests of the final pool, as the robot runs do, returns a truly better
  one (median true value 0.0062 -> 0.0016 for pso, 0.0102 -> 0.0028 for
  pso_nr; ratio 0.2-0.6 over five seed sets) with a more honest estimate.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from swarm_pso_node.learning.benchmarks import NoisyBenchmark
from swarm_pso_node.learning.optimisers.base import OptimiserConfig
from swarm_pso_node.learning.swarm_driver import run_function_swarm

BUDGET, SEEDS, DIM = 150, 21, 5
SEED0 = int(os.environ.get('NOISE_SEED0', '0'))
PER_ITER = {'pso': 1, 'pso_nr': 2, 'pso_ocba': 4}


def final_bests(alg: str, **noise) -> tuple[float, float]:
    """(median true value of the final best, median over-estimation of it)."""
    bench = NoisyBenchmark('sphere', DIM, **noise)
    c = OptimiserConfig(algorithm=alg, dim=DIM, n_robots=2, population=10, w=0.6, vmax=5.12,
                        init_low=-5.12, init_high=5.12, bounds_low=-5.12, bounds_high=5.12,
                        neighbourhood='global', reevaluations=1, ocba_n0=2, ocba_delta=2,
                        ocba_budget=4)
    trues, over = [], []
    for s in range(SEED0, SEED0 + SEEDS):
        fin = run_function_swarm(c, bench.fitness, BUDGET // PER_ITER[alg], s,
                                 true_fitness=bench.true_value)['final']
        trues.append(fin['best_true'])
        over.append(fin['best_true'] + fin['best_estimate'])   # true - estimated value
    return float(np.median(trues)), float(np.median(over))


@pytest.fixture(scope='module')
def gaussian():
    return {alg: final_bests(alg, sigma=0.1) for alg in PER_ITER}


def test_equal_budget():
    """The comparison is fair: every algorithm spends (almost) the same evaluations."""
    bench = NoisyBenchmark('sphere', DIM, sigma=0.1)
    evals = {}
    for alg in PER_ITER:
        c = OptimiserConfig(algorithm=alg, dim=DIM, n_robots=2, population=10,
                            neighbourhood='global', ocba_n0=2, ocba_delta=2, ocba_budget=4)
        evals[alg] = run_function_swarm(c, bench.fitness, 20 // PER_ITER[alg], 0)['final']['evaluations']
    assert evals['pso'] == evals['pso_ocba'] == 200, evals
    assert 190 <= evals['pso_nr'] <= 200, evals          # no re-evaluation at iteration 0


def test_ocba_beats_pso_under_gaussian_noise(gaussian):
    assert gaussian['pso_ocba'][0] < 0.75 * gaussian['pso'][0], gaussian


def test_pso_nr_overestimates_less_than_pso(gaussian):
    # Re-evaluation + aggregation: the reported best is closer to its true value.
    assert gaussian['pso_nr'][1] < 0.75 * gaussian['pso'][1], gaussian
    assert gaussian['pso_ocba'][1] < 0.75 * gaussian['pso'][1], gaussian


def retest_vs_estimate(alg: str, **noise) -> dict[str, float]:
    """Medians over the seeds: true value and over-estimation of the returned best, when it
    is the best estimate ('estimate') or the best of 5 re-tests of the final pool ('retest',
    the robot runs' final-pool selection, lecture W11)."""
    bench = NoisyBenchmark('sphere', DIM, **noise)
    c = OptimiserConfig(algorithm=alg, dim=DIM, n_robots=2, population=10, w=0.6, vmax=5.12,
                        init_low=-5.12, init_high=5.12, bounds_low=-5.12, bounds_high=5.12,
                        neighbourhood='global', reevaluations=1)
    rows = {'estimate_true': [], 'retest_true': [], 'estimate_over': [], 'retest_over': []}
    for s in range(SEED0, SEED0 + SEEDS):
        out = run_function_swarm(c, bench.fitness, BUDGET // PER_ITER[alg], s,
                                 true_fitness=bench.true_value, pool_runs=5)
        fin, ret = out['final'], out['retest']
        rows['estimate_true'].append(fin['best_true'])
        rows['retest_true'].append(ret['best_true'])
        rows['estimate_over'].append(fin['best_true'] + fin['best_estimate'])
        rows['retest_over'].append(ret['best_true'] + ret['retest_mean'])
    return {k: float(np.median(v)) for k, v in rows.items()}


@pytest.fixture(scope='module')
def rare_outliers():
    """Rare "negative" outliers of the minimised value (they make a candidate look better
    by 0.5 with p = 0.01, lecture W11's Bernoulli noise), pso and pso_nr."""
    return {alg: retest_vs_estimate(alg, bernoulli_amplitude=-0.5, bernoulli_p=0.01)
            for alg in ('pso', 'pso_nr')}


def test_rare_outliers_become_the_best_estimate_of_pso(rare_outliers):
    # Measured (seeds 0-20): the median returned best of pso over-estimates by the full
    # 0.5 outlier, i.e. it is a lucky sample kept as personal best for ever.
    assert rare_outliers['pso']['estimate_over'] > 0.4, rare_outliers


def test_re_evaluation_lowers_the_over_estimation_of_the_best(rare_outliers):
    # Measured: median over-estimation 0.50 (pso) vs 0.11 (pso_nr): aggregated samples.
    assert rare_outliers['pso_nr']['estimate_over'] < 0.5 * rare_outliers['pso']['estimate_over'], \
        rare_outliers


@pytest.mark.parametrize('alg', ['pso', 'pso_nr'])
def test_choosing_the_returned_best_by_re_test_handles_rare_outliers(rare_outliers, alg):
    # Measured, true value of the returned best, estimate -> re-test choice: pso 0.0062 ->
    # 0.0016, pso_nr 0.0102 -> 0.0028 (seeds 0-20); ratio 0.20-0.60 over NOISE_SEED0 =
    # 0, 100, 200, 300, 400.
    r = rare_outliers[alg]
    assert r['retest_true'] < 0.75 * r['estimate_true'], r


def test_the_re_tested_mean_is_a_far_more_honest_estimate_than_pso_s(rare_outliers):
    # Measured: median over-estimation 0.5 (the outlier) -> 0.0-0.1 (at most one outlier
    # among the 5 re-tests of the chosen candidate).
    r = rare_outliers['pso']
    assert r['retest_over'] < 0.5 * r['estimate_over'], r


def test_negative_bernoulli_hurts_pso_more_than_positive():
    pos, _ = final_bests('pso', bernoulli_amplitude=0.5, bernoulli_p=0.05)
    neg, _ = final_bests('pso', bernoulli_amplitude=-0.5, bernoulli_p=0.05)
    assert neg > 3.0 * pos + 1e-4, (pos, neg)
