"""RobotLearner, the per-step state machine both runners drive (no ROS, no physics)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.learner import RobotLearner
from swarm_pso_node.learning.protocol import CandidateReport, ShareMessage

PERIOD = 0.128


def _exp(**learning):
    base = ['robots=3', 'seed=5', 'optimiser.population=6', 'learning.iterations=3',
            'learning.eval_s=1.0', 'learning.randomise_s=0.256', 'learning.final_runs=3',
            'learning.final_eval_s=0.512', 'learning.barrier_timeout_s=5.0']
    return experiment.load(None, base + [f'learning.{k}={v}' for k, v in learning.items()])


def _world(learners, steps, dead=(), readings=None):
    """Step learners with synthetic readings; deliver messages at once; dead robots stay silent."""
    rng = np.random.default_rng(0)
    for step in range(steps):
        t = step * PERIOD
        for lr in learners:
            if lr.index in dead or lr.finished:
                continue
            prox = readings(step, lr.index) if readings else rng.uniform(0, 0.3, 9)
            lr.on_reading(step, t, prox, prox)
            for msg in lr.outbox:
                for other in learners:
                    if other is not lr:
                        other.on_message(msg)
            lr.outbox.clear()
        if all(lr.finished or lr.index in dead for lr in learners):
            return step
    return steps


def _learners(exp, hook=None):
    return [RobotLearner(experiment.learner_config(exp, k, 9),
                         on_iteration=(lambda r, k=k: hook(k, r)) if hook else None)
            for k in range(exp['robots'])]


def test_a_swarm_learns_through_all_iterations_and_the_final_test():
    exp = _exp()
    seen = []
    learners = _learners(exp, lambda k, r: seen.append((k, r['iteration'])))
    _world(learners, 5000)
    assert all(lr.finished for lr in learners)
    assert sorted(seen) == [(k, i) for k in range(3) for i in range(3)]
    # pso_nr with 2 particles per robot: 2 evaluations, then 2 + 2 re-evaluations.
    assert all(lr.agent.evaluations == 2 + 4 + 4 for lr in learners)
    # Every robot tested the same best solution, and the 3 final runs are split 1 each.
    bests = {tuple(lr.final_best[0]) for lr in learners}
    assert len(bests) == 1
    assert [len(lr.final_samples) for lr in learners] == [1, 1, 1]
    rec = learners[0].final_record()
    assert json.loads(json.dumps(rec))['samples'] == learners[0].final_samples


def test_same_seed_same_records_different_seed_different():
    def run(seed):
        out = []
        exp = _exp()
        exp['seed'] = seed
        _world(_learners(exp, lambda k, r: out.append(r['fitness_samples'])), 5000)
        return out
    assert run(5) == run(5)
    assert run(5) != run(6)


def test_a_dead_neighbour_is_waited_for_once_then_dropped():
    exp = _exp()
    learners = _learners(exp)
    steps = _world(learners, 20000, dead={1})
    assert steps < 20000
    assert learners[0].finished and learners[2].finished
    assert 1 in learners[0].stale and 1 in learners[2].stale
    # Ring of 3: both survivors have robot_1 as a neighbour; after the first timeout they
    # stop waiting for it, so the run takes about one barrier timeout longer, not three.
    alive_only = _world(_learners(_exp()), 20000)
    timeout_steps = round(5.0 / PERIOD)
    assert steps < alive_only + 2 * timeout_steps


def test_lying_messages_are_rejected_and_counted():
    exp = _exp()
    lr = _learners(exp)[0]
    good = ShareMessage('robot_1', 1, 0, 0, 0, True, [])
    assert lr.on_message(good)
    from swarm_pso_node.learning.protocol import CandidateId
    from swarm_pso_node.learning.stats import RunningStats
    nan = CandidateReport(CandidateId(2, 0), np.full(24, np.nan), RunningStats(1, 0.5, 0.0), True)
    short = CandidateReport(CandidateId(2, 0), np.zeros(5), RunningStats(1, 0.5, 0.0), True)
    huge = CandidateReport(CandidateId(2, 0), np.zeros(24), RunningStats(1, np.inf, 0.0), True)
    for rep in (nan, short, huge):
        assert not lr.on_message(ShareMessage('robot_1', 1, 0, 0, 0, True, [rep]))
    assert not lr.on_message(ShareMessage('robot_9', 9, 0, 0, 0, True, []))
    assert not lr.on_message(ShareMessage('robot_1', 1, 0, 10_000, 0, True, []))
    assert lr.rejected == 5


def test_checkpoint_restore_continues_identically():
    exp = _exp()
    checkpoints, records_a = {}, []

    def hook(k, r):
        records_a.append((k, r['iteration'], r['fitness_samples']))
        if r['iteration'] == 0:
            checkpoints[k] = json.loads(json.dumps(learners[k].checkpoint()))
    # Readings that do not depend on time, so a replay from a later step sees the same.
    def constant(step, k):
        return np.full(9, 0.1 * k)
    learners = _learners(exp, hook)
    _world(learners, 5000, readings=constant)

    # Rebuild every robot from its iteration-0 checkpoint and replay from there.
    records_b = []
    restored = _learners(exp, lambda k, r: records_b.append((k, r['iteration'], r['fitness_samples'])))
    for lr in restored:
        lr.restore(checkpoints[lr.index])
        assert lr.epoch == 1 and lr.agent.iteration == 1
    _world(restored, 5000, readings=constant)
    assert records_b == [r for r in records_a if r[1] >= 1]


def test_restore_rejects_a_foreign_checkpoint():
    exp = _exp()
    a, b = _learners(exp)[:2]
    with pytest.raises(ValueError, match='robot_1'):
        b.restore(a.checkpoint())


def test_deploy_mode_runs_fixed_weights_without_learning():
    exp = _exp()
    w = [0.0] * 24
    w[9] = w[21] = 10.0            # straight ahead
    cfg = experiment.learner_config(exp, 0, 9, deploy_weights=w)
    lr = RobotLearner(cfg)
    for step in range(100):
        left, right = lr.on_reading(step, step * PERIOD, np.zeros(9))
        assert left == pytest.approx(right)
    assert lr.phase == 'deploy' and len(lr.deploy_samples) == 100 // round(1.0 / PERIOD)
    assert lr.agent.evaluations == 0


def test_async_mode_does_not_wait_for_anyone():
    exp = _exp(sync='async')
    learners = _learners(exp)
    steps = _world(learners, 20000, dead={1})
    assert learners[0].finished and learners[2].finished
    # Learning never waits; only agreeing on the final best waits once for the dead robot.
    alive_only = _world(_learners(_exp(sync='async')), 20000)
    assert steps <= alive_only + round(5.0 / PERIOD) + 1


def _pool_table(learners):
    """Re-test samples of every pool candidate over all robots, from the final records."""
    recs = [lr.final_record() for lr in learners]
    pool = recs[0]['pool']
    samples = {j: [] for j in range(len(pool))}
    for r in recs:
        for j, v in r['pool_samples'].items():
            samples[int(j)] += v
    return recs, pool, samples


def test_final_pool_is_retested_and_the_best_retested_mean_is_final_tested():
    exp = _exp(pool_runs=4)
    learners = _learners(exp)
    _world(learners, 20000)
    assert all(lr.finished for lr in learners)
    recs, pool, samples = _pool_table(learners)
    assert len(pool) == 6                               # the whole final pool: 6 personal bests
    assert [p['estimate'] for p in pool] == sorted((p['estimate'] for p in pool), reverse=True)
    assert all(len(v) == 4 for v in samples.values())   # 4 runs each, spread over the robots
    # Never re-tested by its claimant; the score is the median of the others' means
    # (of two: their mean).
    scores = []
    for j in range(6):
        by = {r['robot']: r['pool_samples'][str(j)] for r in recs if str(j) in r['pool_samples']}
        assert pool[j]['robot'] not in by and len(by) == 2
        means = [float(np.mean(v)) for v in by.values()]
        scores.append(sum(means) / 2)
        assert pool[j]['retest_mean'] == pytest.approx(scores[-1])
        assert pool[j]['retest_by'] == sorted(by)
    best = max(range(6), key=lambda j: (scores[j], -j))     # first in pool order on ties
    for r in recs:                                      # everyone agrees, on the right one
        assert r['selection'] == 'retest'
        assert r['pool'] == pool
        assert r['best_retest_mean'] == pytest.approx(scores[best])
        assert r['best_position'] == learners[0].final_pool()[best][3].position.tolist()
        assert r['in_run_best']['estimate'] == pool[0]['estimate']
    assert len({r['step'] for r in recs}) == 1          # the final test started together


def test_pool_of_one_with_idle_slots_keeps_the_robots_in_step():
    exp = _exp(pool_size=1, pool_runs=5)                # 5 runs on the 2 others: 3, 2 + idle
    learners = _learners(exp)
    _world(learners, 20000)
    recs, pool, samples = _pool_table(learners)
    assert len(pool) == 1 and len(samples[0]) == 5
    runs = {r['robot']: len(r['pool_samples'].get('0', [])) for r in recs}
    assert runs.pop(pool[0]['robot']) == 0                # the claimant does not confirm itself
    assert sorted(runs.values()) == [2, 3]
    assert len({r['step'] for r in recs}) == 1
    assert all(r['best_position'] == r['in_run_best']['position'] for r in recs)


def test_pool_runs_zero_tests_the_best_estimate():
    exp = _exp(pool_runs=0)
    learners = _learners(exp)
    _world(learners, 20000)
    for lr in learners:
        rec = lr.final_record()
        assert rec['selection'] == 'estimate' and rec['pool'] == []
        assert rec['best_position'] == rec['in_run_best']['position']
        assert rec['best_fitness_estimate'] == rec['in_run_best']['estimate']


@pytest.mark.parametrize('sensing', ['measured', 'original'])
def test_fitness_proximity_term_uses_the_configured_readings(sensing):
    exp = _exp(fitness_sensing=sensing)
    lr = RobotLearner(experiment.learner_config(exp, 0, 9))
    samples = []
    lr.on_iteration = lambda r: samples.extend(r['fitness_samples'])
    for step in range(400):       # the measured reading says contact, the true one free
        lr.on_reading(step, step * PERIOD, np.ones(9), np.zeros(9))
        if samples:
            break
    assert samples
    if sensing == 'measured':
        assert all(f == 0.0 for f in samples)          # (1 - i) = 0 on every step
    else:
        assert any(f > 0.0 for f in samples)


def test_every_iteration_records_the_diversity_of_the_swarms_personal_bests():
    from swarm_pso_node.learning.diversity import euclidean_diversity, social_entropy
    from swarm_pso_node.learning.results import diversity_table
    exp = _exp(pool_runs=0)
    records = {k: [] for k in range(3)}
    learners = []

    def hook(k, r):
        # What the agents hold: every robot's personal bests of this iteration (set before sharing).
        pb = np.concatenate([lr.agent.pbest_pos for lr in learners])
        records[k].append((r, pb))
    learners.extend(_learners(exp, hook))
    _world(learners, 20000)
    for k in range(3):
        assert [r['iteration'] for r, _ in records[k]] == [0, 1, 2]
        for r, pb in records[k]:
            d = r['swarm_diversity']
            assert d['pbests'] == 6 and d['robots'] == 3
            assert 'diversity' not in r                      # the old per-robot field is gone
    for r, pb in records[0] + records[1] + records[2]:
        assert r['swarm_diversity']['euclidean'] == pytest.approx(euclidean_diversity(pb))
        assert r['swarm_diversity']['entropic'] == pytest.approx(social_entropy(pb))
        assert r['swarm_diversity']['euclidean'] > 0
    rows = diversity_table({f'robot_{k}': [r for r, _ in records[k]] for k in range(3)})
    assert [row['iteration'] for row in rows] == [0, 1, 2]
    assert rows[0]['euclidean'] == records[0][0][0]['swarm_diversity']['euclidean']
