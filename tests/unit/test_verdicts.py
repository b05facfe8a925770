"""Verdict statistics of the reproductions (swarm_bringup/verdicts.py): TOST, power,
Holm, and the three verdicts on synthetic sweeps."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from swarm_bringup import verdicts
from swarm_bringup.reproduce import evaluate, evaluate_all

A = np.array([0.61, 0.55, 0.58, 0.63, 0.57, 0.60, 0.59, 0.62, 0.56, 0.60])
B = np.array([0.59, 0.57, 0.60, 0.58, 0.61, 0.55, 0.60, 0.58, 0.59, 0.57, 0.62, 0.56])


def runs(config: dict, xs, metric: str = 'final_mean') -> list[dict]:
    return [{'status': 'ok', 'config': config, 'seed': i, 'metrics': {metric: float(x)}}
            for i, x in enumerate(xs)]


def test_tost_is_two_one_sided_welch_tests() -> None:
    m = 0.02
    # H0 a - b <= -m (shift a by +m) and H0 a - b >= m (shift a by -m), one-sided Welch each.
    low = stats.ttest_ind(A + m, B, equal_var=False, alternative='greater').pvalue
    high = stats.ttest_ind(A - m, B, equal_var=False, alternative='less').pvalue
    assert verdicts.tost(A, B, m) == pytest.approx(max(low, high), rel=1e-9)
    from statsmodels.stats.weightstats import ttost_ind
    assert verdicts.tost(A, B, m) == pytest.approx(ttost_ind(A, B, -m, m, usevar='unequal')[0])
    assert verdicts.shifted_p(A, B, -m, 'larger') == pytest.approx(low, rel=1e-9)
    x, v = A, 0.58
    low1 = stats.ttest_1samp(x, v - m, alternative='greater').pvalue
    high1 = stats.ttest_1samp(x, v + m, alternative='less').pvalue
    assert verdicts.tost_1samp(x, v, m) == pytest.approx(max(low1, high1), rel=1e-9)


def _power_two_sample(d: float, n: int, alpha: float, one_sided: bool) -> float:
    """Power of the two-sample t-test (equal n) from the noncentral t distribution."""
    df, nc = 2 * n - 2, d * np.sqrt(n / 2)
    if one_sided:
        return float(stats.nct.sf(stats.t.ppf(1 - alpha, df), df, nc))
    crit = stats.t.ppf(1 - alpha / 2, df)
    return float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))


@pytest.mark.parametrize('d,alpha,one_sided', [(0.5, 0.05, False), (0.8, 0.01, False),
                                               (0.3, 0.05, True)])
def test_runs_needed_is_the_smallest_n_with_80_percent_power(d, alpha, one_sided) -> None:
    from statsmodels.stats.power import TTestIndPower
    n = verdicts.runs_needed(d, alpha, one_sided=one_sided)
    assert n == int(np.ceil(TTestIndPower().solve_power(
        effect_size=d, alpha=alpha, power=0.8, alternative='larger' if one_sided else 'two-sided')))
    assert _power_two_sample(d, n, alpha, one_sided) >= 0.8
    assert _power_two_sample(d, n - 1, alpha, one_sided) < 0.8
    assert n == 64 if (d, alpha, one_sided) == (0.5, 0.05, False) else True   # Cohen's table
    assert verdicts.runs_needed(0.0, 0.05) is None
    from statsmodels.stats.power import TTestPower
    one = verdicts.runs_needed(d, alpha, two_sample=False)
    assert TTestPower().power(effect_size=d, nobs=one, alpha=alpha) >= 0.8
    assert one == 2 or TTestPower().power(effect_size=d, nobs=one - 1, alpha=alpha) < 0.8
    big = verdicts.runs_needed(5.0, 0.002)        # where statsmodels' solve_power gives up
    assert _power_two_sample(5.0, big, 0.002, False) >= 0.8 > _power_two_sample(5.0, big - 1, 0.002, False)
    assert verdicts.runs_needed(d, alpha, test='mwu') >= n                    # less efficient


def test_holm_against_a_hand_computed_example() -> None:
    assert verdicts.holm([0.01, 0.04, 0.03, 0.5]) == pytest.approx([0.04, 0.09, 0.09, 0.5])


@pytest.mark.parametrize('n,expected', [(5, 'inconclusive'), (200, 'reproduced')])
def test_one_distribution_equality_needs_enough_runs(n, expected) -> None:
    rng = np.random.default_rng(11)
    results = runs({'v': 'a'}, rng.normal(0.6, 0.08, n)) + runs({'v': 'b'}, rng.normal(0.6, 0.08, n))
    for expect in ('equal', 'not_less', 'not_greater'):
        row = evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': expect,
                        'margin': 0.03}, results)
        assert row['verdict'].startswith(expected), (expect, row)
        if expected == 'inconclusive':
            assert row['runs_needed'] and row['runs_needed'] > n
    # p >= 0.05 of a difference test alone is no reproduction
    row = evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'equal',
                    'margin': 0.03}, results[:5] + results[n:n + 5])
    assert verdicts.difference_p(*(np.array([r['metrics']['final_mean'] for r in part])
                                   for part in (results[:5], results[n:n + 5]))) >= 0.05
    assert row['verdict'].startswith('inconclusive')


def test_equality_outside_the_margin_is_contradicted() -> None:
    rng = np.random.default_rng(3)
    results = runs({'v': 'a'}, rng.normal(0.70, 0.02, 50)) + runs({'v': 'b'}, rng.normal(0.60, 0.02, 50))
    claim = {'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'margin': 0.03}
    assert evaluate({**claim, 'expect': 'equal'}, results)['verdict'] == 'contradicted'
    assert evaluate({**claim, 'expect': 'not_greater'}, results)['verdict'] == 'contradicted'
    assert evaluate({**claim, 'expect': 'not_less'}, results)['verdict'] == 'reproduced'
    with pytest.raises(verdicts.ClaimError, match='needs a margin'):
        evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'equal'}, results)


def test_ranking_is_reproduced_only_when_every_pair_is_significant() -> None:
    rng = np.random.default_rng(5)
    few = (runs({'v': 'a'}, 0.50 + 0.05 * np.array([0.3, -0.4, 0.2, 0.1]))
           + runs({'v': 'b'}, 0.48 + 0.05 * np.array([-0.2, 0.4, -0.3, 0.0])))
    order = [{'v': 'a'}, {'v': 'b'}]
    row = evaluate({'kind': 'ranking', 'order': order}, few)
    assert row['verdict'].startswith('inconclusive (same order)')
    many = runs({'v': 'a'}, rng.normal(0.50, 0.05, 200)) + runs({'v': 'b'}, rng.normal(0.45, 0.05, 200))
    assert evaluate({'kind': 'ranking', 'order': order}, many)['verdict'] == 'reproduced'
    assert evaluate({'kind': 'ranking', 'order': order[::-1]}, many)['verdict'] == 'contradicted'
    row = evaluate({'kind': 'ranking', 'order': order[::-1]}, few)
    assert row['verdict'].startswith('inconclusive (~')          # wrong order, not significant
    # a compare claim likewise
    claim = {'kind': 'compare', 'a': order[0], 'b': order[1], 'expect': 'greater'}
    assert evaluate(claim, many)['verdict'] == 'reproduced'
    assert evaluate({**claim, 'expect': 'less'}, many)['verdict'] == 'contradicted'
    assert evaluate(claim, few)['verdict'].startswith('inconclusive (~')


def test_mann_whitney_when_the_paper_uses_it() -> None:
    rng = np.random.default_rng(9)
    results = runs({'v': 'a'}, rng.normal(0.5, 0.05, 30)) + runs({'v': 'b'}, rng.normal(0.46, 0.05, 30))
    row = evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'greater',
                    'test': 'mwu'}, results)
    a = np.array([r['metrics']['final_mean'] for r in results[:30]])
    b = np.array([r['metrics']['final_mean'] for r in results[30:]])
    assert row['p'] == pytest.approx(stats.mannwhitneyu(a, b, alternative='two-sided').pvalue)
    with pytest.raises(verdicts.ClaimError, match='test must be'):
        evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'greater',
                  'test': 'vibes'}, results)


def test_holm_runs_over_the_papers_claims() -> None:
    rng = np.random.default_rng(2)
    # a difference with p about 0.02 alone, and two claims with no effect beside it
    results = (runs({'v': 'a'}, rng.normal(0.52, 0.05, 20)) + runs({'v': 'b'}, rng.normal(0.48, 0.05, 20))
               + runs({'v': 'c'}, rng.normal(0.5, 0.05, 20)) + runs({'v': 'd'}, rng.normal(0.5, 0.05, 20)))
    lone = {'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'greater'}
    p = evaluate(lone, results)['p']
    assert 0.05 / 3 < p < 0.05 and evaluate(lone, results)['verdict'] == 'reproduced'
    null = {'kind': 'compare', 'a': {'v': 'c'}, 'b': {'v': 'd'}, 'expect': 'greater'}
    rows = evaluate_all([lone, null, {**null, 'expect': 'less'}], results)
    assert rows[0]['support_holm'] == pytest.approx(min(1.0, 3 * p))
    assert rows[0]['verdict'].startswith('inconclusive')


def test_values_bounds_quick_and_fan_cells() -> None:
    rng = np.random.default_rng(4)
    results = (runs({'v': 'a'}, rng.normal(0.40, 0.02, 40)) + runs({'v': 'b'}, rng.normal(0.30, 0.02, 40))
               + runs({'v': 'c'}, rng.normal(0.30, 0.02, 40)) + runs({'v': 'd'}, rng.normal(0.20, 0.02, 40)))
    a, b, c, d = ({'v': k} for k in 'abcd')
    value = {'kind': 'value', 'select': a, 'published': 0.40, 'margin': 0.02}
    assert evaluate(value, results)['verdict'] == 'reproduced'
    assert evaluate({**value, 'published': 0.80}, results)['verdict'] == 'contradicted'
    bound = {'kind': 'bound', 'select': a, 'than': 0.35, 'expect': 'greater'}
    assert evaluate(bound, results)['verdict'] == 'reproduced'
    assert evaluate({**bound, 'expect': 'less'}, results)['verdict'] == 'contradicted'
    fan = {'kind': 'fan_ranking', 'order': [a, b, d], 'symbols': ['>>', '>>', '>>']}
    row = evaluate(fan, results)
    assert row['verdict'] == 'reproduced' and row['ours'].startswith('#1 a (>>, >>), #2 b (>>)')
    tie = {'kind': 'fan_ranking', 'order': [a, b, c], 'symbols': ['>>', '>>', '='], 'margin': 0.03}
    assert evaluate(tie, results)['verdict'] == 'reproduced'
    assert evaluate({**fan, 'order': [b, a, d]}, results)['verdict'] == 'contradicted'
    rows = evaluate_all([fan, {'kind': 'compare', 'a': a, 'b': {'v': 'z'}, 'expect': 'less'}],
                        results, quick=True)
    assert [r['verdict'] for r in rows] == ['not conclusive (quick run)', 'not evaluated']
    assert rows[0]['would_be'] == 'reproduced'
    assert verdicts.counts(evaluate_all([fan, value], results)) == {
        'reproduced': 2, 'contradicted': 0, 'inconclusive': 0}


def test_spread_and_drop_claims() -> None:
    rng = np.random.default_rng(8)
    results = (runs({'v': 'steady'}, rng.normal(0.6, 0.02, 60)) + runs({'v': 'wild'}, rng.normal(0.6, 0.10, 60))
               + runs({'v': 'real'}, rng.normal(0.456, 0.03, 60)) + runs({'v': 'sim'}, rng.normal(0.6, 0.03, 60)))
    spread = {'kind': 'spread', 'a': {'v': 'steady'}, 'b': {'v': 'wild'}, 'expect': 'less'}
    assert evaluate(spread, results)['verdict'] == 'reproduced'
    assert evaluate({**spread, 'expect': 'greater'}, results)['verdict'] == 'contradicted'
    a, b = (np.array([r['metrics']['final_mean'] for r in results if r['config']['v'] == v])
            for v in ('steady', 'wild'))
    assert evaluate(spread, results)['p'] == pytest.approx(stats.levene(a, b, center='median').pvalue)
    drop = {'kind': 'drop', 'a': {'v': 'real'}, 'b': {'v': 'sim'}, 'published': 0.24, 'margin': 0.05}
    row = evaluate(drop, results)
    assert row['verdict'] == 'reproduced' and row['drop'] == pytest.approx(0.24, abs=0.02)
    assert evaluate({**drop, 'published': 0.5}, results)['verdict'] == 'contradicted'
    small = results[:3] + results[60:63] + results[120:123] + results[180:183]
    assert evaluate(drop, small)['verdict'].startswith('inconclusive (~')


def test_drop_is_judged_by_t_with_welch_satterthwaite_df() -> None:
    # Hand computation of the delta-method drop test on 3 + 3 runs: with so few runs a
    # normal z would give a far smaller p-value than Student's t on the pooled df.
    a, b = np.array([0.40, 0.46, 0.43]), np.array([0.60, 0.55, 0.62])
    results = runs({'v': 'limited'}, a) + runs({'v': 'full'}, b)
    row = evaluate({'kind': 'drop', 'a': {'v': 'limited'}, 'b': {'v': 'full'},
                    'published': 0.17, 'margin': 0.05}, results)
    r = a.mean() / b.mean()
    va, vb = (r * r * x.var(ddof=1) / x.size / x.mean() ** 2 for x in (a, b))
    se, df = np.sqrt(va + vb), (va + vb) ** 2 / (va ** 2 / 2 + vb ** 2 / 2)
    drop = 1 - r
    assert row['drop'] == pytest.approx(drop)
    support = max(stats.t.sf((drop - 0.12) / se, df), stats.t.cdf((drop - 0.22) / se, df))
    contra = min(stats.t.sf((drop - 0.22) / se, df), stats.t.cdf((drop - 0.12) / se, df))
    assert row['support'] == pytest.approx(support) and row['contra'] == pytest.approx(contra)
    assert contra > stats.norm.sf((drop - 0.22) / se)                # t is the wider tail
    exact = runs({'v': 'limited'}, [0.4] * 3) + runs({'v': 'full'}, [0.5] * 3)   # no spread
    claim = {'kind': 'drop', 'a': {'v': 'limited'}, 'b': {'v': 'full'}, 'margin': 0.05}
    assert evaluate({**claim, 'published': 0.2}, exact)['verdict'] == 'reproduced'
    assert evaluate({**claim, 'published': 0.5}, exact)['verdict'] == 'contradicted'


def test_bad_claims_are_one_line_errors_before_any_run() -> None:
    for claim, message in (({'kind': 'vibes'}, 'unknown kind'),
                           ({'kind': 'compare', 'a': {}, 'b': {}}, 'needs expect'),
                           ({'kind': 'compare', 'a': {}, 'b': {}, 'expect': 'equal'}, 'needs a margin'),
                           ({'kind': 'value', 'select': {}, 'published': 1}, 'needs a margin'),
                           ({'kind': 'fan_ranking', 'order': [{}, {}, {}], 'symbols': ['>>', '=', '>>']},
                            'needs a margin'),
                           ({'kind': 'fan_ranking', 'order': [{}, {}], 'symbols': ['>>']}, '3 configurations'),
                           ({'kind': 'bound', 'select': {}, 'than': 1, 'expect': 'equal'}, 'greater or less')):
        with pytest.raises(verdicts.ClaimError, match=message) as err:
            verdicts.check(claim)
        assert '\n' not in str(err.value)


def _records(path, algorithm: str, members: dict[int, dict[int, list[float]]]) -> None:
    """One robot's iteration records in the optimisers' layout: ``position`` is the member
    evaluated in that iteration, the personal best is elsewhere (PSO) or the same (GA)."""
    import json
    lines = []
    for it, parts in members.items():
        particles = []
        for p, x in parts.items():
            part = {'particle': p, 'position': x, 'next_position': [v + 1 for v in x],
                    'pbest_position': [v * 10 for v in x] if algorithm == 'pso' else x}
            part.update({'velocity': [0.0] * len(x)} if algorithm == 'pso' else {'kept': True})
            particles.append(part)
        lines.append({'type': 'iteration', 'iteration': it, 'algorithm': algorithm,
                      'particles': particles})
    path.write_text(''.join(json.dumps(r) + '\n' for r in lines))


@pytest.mark.parametrize('algorithm', ['pso', 'ga_nr'])
def test_population_diversity_by_hand(tmp_path, algorithm) -> None:
    from swarm_bringup import report
    # members at (0, 0), (3, 0), (0, 4): distances 3, 4, 5 -> D_eu = 4; clusters merge at
    # h = 3 and 4: D_en = log2(3) * 3 + H(2/3, 1/3) * 1; iteration 1 doubles every distance
    first = {0: [0.0, 0.0], 1: [3.0, 0.0], 2: [0.0, 4.0]}
    for k in range(3):
        _records(tmp_path / f'robot_{k}.jsonl', algorithm,
                 {0: {k: first[k]}, 1: {k: [2 * v for v in first[k]]}})
    rows = report.population_diversity(tmp_path)
    h = -(2 / 3 * np.log2(2 / 3) + 1 / 3 * np.log2(1 / 3))
    assert [r['iteration'] for r in rows] == [0, 1]
    assert rows[0]['euclidean'] == pytest.approx(4.0)
    assert rows[0]['entropic'] == pytest.approx(3 * np.log2(3) + h)
    assert rows[1]['euclidean'] == pytest.approx(8.0)
    m = report.population_metrics(rows)
    assert m['pop_diversity_euclidean_final'] == pytest.approx(2.0)
    assert m['pop_diversity_entropic_final'] == pytest.approx(2.0)
    assert m['pop_diversity_eu_minus_en_final'] == pytest.approx(0.0)
    # a homogeneous learner's replicas record the same members: counted once
    _records(tmp_path / 'robot_3.jsonl', algorithm, {0: first, 1: {0: [0.0, 0.0]}})
    rows = report.population_diversity(tmp_path)
    assert rows[0]['members'] == 3 and rows[0]['euclidean'] == pytest.approx(4.0)
    # an iteration a robot has no record of is left out
    _records(tmp_path / 'robot_4.jsonl', algorithm, {0: {9: [1.0, 1.0]}})
    assert [r['iteration'] for r in report.population_diversity(tmp_path)] == [0]


@pytest.mark.parametrize('ppr', [1, 2])
def test_ga_selects_the_best_half_of_the_whole_population(monkeypatch, ppr) -> None:
    """Pugh 2006 Sec. 3.1: "GA uses elitism to select the best half of the population as the
    parent set, and then applies Roulette Wheel sampling to replenish the missing
    chromosomes"; with the global exchange every robot computes the same population."""
    from swarm_pso_node.learning.optimisers import ga, make_agent
    from swarm_pso_node.learning.optimisers.base import OptimiserConfig
    n_robots, population = 6, 6 * ppr
    config = OptimiserConfig(algorithm='ga_nr', dim=4, n_robots=n_robots, population=population,
                             init_low=-5.0, init_high=5.0, bounds_low=None, bounds_high=None,
                             ga_crossover=0.0, ga_mutation=0.0, neighbourhood='global')
    agents = [make_agent(config, k, np.random.default_rng(10 + k)) for k in range(n_robots)]
    fitness = lambda x: 1.0 / (1.0 + float(np.sum(x ** 2)))              # noqa: E731, > 0
    everyone = {}
    for a in agents:
        while (t := a.next_task()) is not None:
            a.tell(t, fitness(t.position))
            everyone[t.id] = (fitness(t.position), t.position.copy())
    draws = []
    real = ga.roulette

    def spy(weights, rng):
        i = real(weights, rng)
        draws.append((weights.copy(), i))
        return i
    monkeypatch.setattr(ga, 'roulette', spy)
    msgs = [a.share() for a in agents]
    before = [(list(a.ids), a.x.copy()) for a in agents]
    for k, a in enumerate(agents):
        assert a.absorb([m for j, m in enumerate(msgs) if j != k])
    ranked = sorted(everyone, key=lambda c: (-everyone[c][0], c.particle))
    best_half = ranked[:population // 2]
    parents = [a.record()['parents'] for a in agents]
    assert all(p == parents[0] for p in parents)                  # the same population everywhere
    assert [tuple(p) for p in parents[0]] == [(c.particle, c.born) for c in best_half]
    means = np.array([everyone[c][0] for c in best_half])
    children = 0
    for (ids, x), a in zip(before, agents):
        for j, cid in enumerate(ids):
            if cid in best_half:                                  # a parent stays as it is
                assert a.ids[j] == cid and np.array_equal(a.x[j], x[j])
            else:                                                 # the rest: roulette offspring
                children += 1
                assert a.ids[j] != cid
                assert any(np.array_equal(a.x[j], everyone[p][1]) for p in best_half)
    assert children == population // 2 and len(draws) == 2 * children   # two parents each
    for weights, i in draws:
        np.testing.assert_allclose(weights, means)                # weights: the parents' fitness
        assert 0 <= i < len(best_half)


def test_constant_samples_give_no_nan_verdicts() -> None:
    results = runs({'v': 'a'}, [0.5] * 4) + runs({'v': 'b'}, [0.5] * 4) + runs({'v': 'c'}, [0.4] * 4)
    same = evaluate({'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'greater'}, results)
    assert same['verdict'] == 'inconclusive (no effect: no number of runs decides it)'
    rows = evaluate_all([{'kind': 'compare', 'a': {'v': 'a'}, 'b': {'v': 'b'}, 'expect': 'equal',
                          'margin': 0.05},
                         {'kind': 'ranking', 'order': [{'v': 'a'}, {'v': 'c'}]}], results)
    assert all(np.isfinite(r['support_holm']) and np.isfinite(r['contra_holm']) for r in rows)
