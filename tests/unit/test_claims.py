"""Claim confirmation during learning (optimiser.confirm_runs, learning/claims.py,
optimisers/pso.py): a neighbour's claimed personal best becomes a social attractor only
after a robot other than its claimant evaluated it, ranked by the median of the
non-claimants' means. No ROS, no physics (the batch test runs the batch engine)."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import helpers

from swarm_pso_node.learning import experiment, faults
from swarm_pso_node.learning.claims import claimant, confirmed_score, confirmers, robust_score
from swarm_pso_node.learning.learner import RobotLearner
from swarm_pso_node.learning.optimisers import make_agent
from swarm_pso_node.learning.optimisers.base import OptimiserConfig
from swarm_pso_node.learning.protocol import CandidateId, CandidateReport, ShareMessage
from swarm_pso_node.learning.stats import RunningStats

PERIOD = 0.128


def cfg(**kw) -> OptimiserConfig:
    base = dict(algorithm='pso', dim=5, n_robots=4, population=8, w=0.6, vmax=5.12,
                init_low=-5.12, init_high=5.12, bounds_low=-5.12, bounds_high=5.12)
    base.update(kw)
    return OptimiserConfig(**base)


def _stats(*xs):
    s = RunningStats()
    s.extend(xs)
    return s


def _msg(sender, it, reports):
    return ShareMessage(f'robot_{sender}', sender, 0, it, 0, False, reports)


def _swarm(config, liars, lie, iterations, seed):
    """Agents on a noisy peak, every robot hearing every other; liars' messages lie.

    Returns the agents, their iteration records and, per record, who had evaluated each
    candidate by the time it was taken and what they measured (kept by this driver, not
    by the agents)."""
    n, ppr = config.n_robots, config.particles_per_robot

    def fitness(x, rng):
        # Fitness in [0, 1] peaked away from the poison, which scores 0 as a robot that
        # stands still does.
        if faults.is_poison(x):
            return 0.0
        peak = 0.05 + 0.9 * np.exp(-np.mean((x - 2.0) ** 2) / 8)
        return float(np.clip(peak + rng.normal(0, 0.02), 0.01, 1.0))
    agents = [make_agent(config, k, np.random.default_rng([seed, k])) for k in range(n)]
    rng = np.random.default_rng(seed)
    evaluated: dict[CandidateId, dict[int, list[float]]] = {}
    records: list[list[tuple[dict, dict]]] = [[] for _ in agents]
    while min(a.iteration for a in agents) < iterations:
        for k, a in enumerate(agents):
            while (t := a.next_task()) is not None:
                f = fitness(t.position, rng)
                a.tell(t, f)
                evaluated.setdefault(t.id, {}).setdefault(k, []).append(f)
        msgs = {}
        for k, a in enumerate(agents):
            m = a.share()
            msgs[k] = faults.lie(m, lie, set(liars), ppr, False) if k in liars else m
        seen = {c: {k: list(v) for k, v in by.items()} for c, by in evaluated.items()}
        for k, a in enumerate(agents):
            if a.absorb([msgs[j] for j in range(n) if j != k]):
                records[k].append((json.loads(json.dumps(a.record())), seen))
    return agents, records


def test_the_rule_is_the_median_of_everyone_but_the_claimant():
    by = {0: _stats(1.0), 1: _stats(0.2, 0.4), 2: _stats(0.5), 3: RunningStats()}
    assert sorted(confirmers(by, 0)) == [1, 2]                # no samples: not an evaluator
    assert confirmed_score(by, 0) == robust_score([0.3, 0.5]) == pytest.approx(0.4)
    assert confirmed_score({0: _stats(1.0)}, 0) is None       # only the claimant: unconfirmed
    assert confirmed_score({0: _stats(0.7)}, 0, alone=True) == 0.7
    assert [claimant(p, 6) for p in (0, 5, 6, 23)] == [0, 0, 1, 3]


@pytest.mark.parametrize('algorithm,neighbourhood,pugh', [
    ('pso', 'global', False), ('pso_nr', 'ring', False), ('pso_nr', 'global', True),
    ('pso_rep', 'closest_k', False), ('pso_ocba', 'global', False), ('pso_ocba', 'ring', True)])
@pytest.mark.parametrize('lie', faults.LIES)
@pytest.mark.parametrize('seed', [1, 2, 3])
def test_an_inflated_claim_never_becomes_an_attractor_before_confirmation(
        algorithm, neighbourhood, pugh, lie, seed):
    config = cfg(algorithm=algorithm, neighbourhood=neighbourhood, pugh_rule=pugh,
                 confirm_runs=1, ocba_budget=4, rep_k=2, population=12)
    liars = {1, 3} if seed == 3 else {2}
    ppr = config.particles_per_robot
    _agents, records = _swarm(config, liars, lie, 6, seed)
    for k, recs in enumerate(records):
        if k in liars:
            continue
        for rec, evaluated in recs:
            for part in rec['particles']:
                cid = CandidateId(*part['nbest'])
                owner = claimant(cid.particle, ppr)
                if owner == k:
                    continue
                # Someone other than the claimant had evaluated it when it was taken.
                others = {i: v for i, v in evaluated.get(cid, {}).items() if i != owner}
                assert others, (k, rec['iteration'], part)
                assert set(part['nbest_by']) - {f'robot_{owner}'}
                if lie == 'poison' and not pugh:
                    # The poison measures 0, everything else >= 0.01: it never wins. (Pugh's
                    # rule takes the best other as the first attractor, whatever its score.)
                    assert max(x for v in others.values() for x in v) > 0.0
    assert all(records[k] for k in range(config.n_robots))
    # Every robot spends as many evaluations per iteration (the barriers line up).
    for i in range(len(records[0])):
        assert len({records[k][i][0]['evaluations'] for k in range(config.n_robots)}) == 1


@pytest.mark.parametrize('lie', faults.LIES)
def test_without_confirmation_the_lie_captures_the_attractor(lie):
    """confirm_runs 0 (the papers' rule): the claim 1.0 is taken on its word at once."""
    config = cfg(algorithm='pso_nr', neighbourhood='global', population=12)
    _agents, records = _swarm(config, {2}, lie, 3, 1)
    ppr = config.particles_per_robot
    for k in (0, 1, 3):
        for rec, _seen in records[k]:
            assert 'confirm' not in rec
            for part in rec['particles']:
                assert claimant(part['nbest'][0], ppr) == 2 and 'nbest_by' not in part


def _two_robots(confirm_runs):
    """Robot 0 of two, one particle each (the round's tasks: ``agent._tasks``)."""
    c = cfg(n_robots=2, population=2, neighbourhood='global', confirm_runs=confirm_runs)
    return make_agent(c, 0, np.random.default_rng(0))          # holds particle 0


def test_an_honest_claim_is_adopted_once_confirmed():
    a = _two_robots(confirm_runs=2)
    there = np.full(5, 2.0)
    claim = CandidateReport(CandidateId(1, 0), there, _stats(0.9), True)
    # Iteration 0: own 0.1, the neighbour claims 0.9 -> not adopted, queued for re-test.
    a.tell(a.next_task(), 0.1)
    a.absorb([_msg(1, 0, [claim])])
    rec = a.record()
    assert rec['particles'][0]['nbest'] == [0, 0]
    assert rec['confirm'] == {'retested': [], 'evaluations': 0, 'pending': [[1, 0]],
                              'queued': [[1, 0]]}
    # Iteration 1: the own new position, then two re-tests of the claimed position.
    tasks = []
    while (t := a.next_task()) is not None:
        tasks.append(t)
        a.tell(t, 0.05 if t.id.particle == 0 else 0.8)
    assert [t.id for t in tasks] == [CandidateId(0, 1), CandidateId(1, 0), CandidateId(1, 0)]
    np.testing.assert_array_equal(tasks[1].position, there)
    a.absorb([_msg(1, 1, [claim])])
    rec = a.record()
    assert rec['particles'][0]['nbest'] == [1, 0]             # confirmed at 0.8 > 0.1
    assert rec['particles'][0]['nbest_by'] == ['robot_0']
    # Nothing pending: the next re-test is the foreign attractor again (equal loads).
    assert rec['confirm'] == {'retested': [[1, 0]], 'evaluations': 2, 'pending': [],
                              'queued': [[1, 0]]}
    assert a.evaluations == 4                                  # re-tests are in the budget
    # The attractor is the claimed position; the claim's own number did not rank it.
    np.testing.assert_array_equal(a.book[CandidateId(1, 0)].position, there)


def test_a_claim_confirmed_low_stays_out_and_is_not_retested_again():
    a = _two_robots(confirm_runs=1)
    claim = CandidateReport(CandidateId(1, 0), np.full(5, 2.0), _stats(1.0), True)
    a.tell(a.next_task(), 0.3)
    a.absorb([_msg(1, 0, [claim])])
    while (t := a.next_task()) is not None:
        a.tell(t, 0.2 if t.id.particle == 0 else 0.0)          # the claim measures 0.0
    a.absorb([_msg(1, 1, [claim])])
    rec = a.record()
    assert rec['particles'][0]['nbest'] == [0, 0]              # own 0.3 beats the measured 0.0
    # Not pending again; the iteration's re-test goes to the own best personal best.
    assert rec['confirm']['pending'] == [] and rec['confirm']['queued'] == [[0, 0]]
    assert [t.id for t in a._tasks] == [CandidateId(0, 2), CandidateId(0, 0)]


def test_the_last_confirmed_candidate_stays_an_attractor_while_a_new_claim_waits():
    a = _two_robots(confirm_runs=1)
    first = CandidateReport(CandidateId(1, 0), np.full(5, 2.0), _stats(0.5), True)
    newer = CandidateReport(CandidateId(1, 1), np.full(5, -2.0), _stats(0.9), True)
    a.tell(a.next_task(), 0.1)
    a.absorb([_msg(1, 0, [first])])
    while (t := a.next_task()) is not None:
        a.tell(t, 0.0 if t.id.particle == 0 else 0.6)
    a.absorb([_msg(1, 1, [newer])])                            # the neighbour moved on
    rec = a.record()
    assert rec['particles'][0]['nbest'] == [1, 0]              # confirmed 0.6, kept
    assert rec['confirm']['pending'] == rec['confirm']['queued'] == [[1, 1]]


def test_confirmation_state_survives_a_checkpoint():
    a = _two_robots(confirm_runs=1)
    a.tell(a.next_task(), 0.1)
    a.absorb([_msg(1, 0, [CandidateReport(CandidateId(1, 0), np.ones(5), _stats(0.9), True)])])
    b = _two_robots(confirm_runs=1)
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    assert b.to_confirm == [CandidateId(1, 0)]
    assert [t.id for t in b._tasks] == [t.id for t in a._tasks]
    old = a.state_dict()
    del old['confirmed'], old['to_confirm']                    # a checkpoint from before
    c = _two_robots(confirm_runs=1)
    c.load_state_dict(json.loads(json.dumps(old)))
    assert c.to_confirm == [] and c.confirmed == {}


def test_off_is_the_papers_rule():
    """confirm_runs 0: no extra evaluation, no new record field, and the attractor is the
    best claim as claimed (here by hand: 0.9 over the own 0.1)."""
    a = _two_robots(confirm_runs=0)
    a.tell(a.next_task(), 0.1)
    a.absorb([_msg(1, 0, [CandidateReport(CandidateId(1, 0), np.ones(5), _stats(0.9), True)])])
    rec = a.record()
    assert rec['particles'][0]['nbest'] == [1, 0] and 'confirm' not in rec
    assert set(rec['particles'][0]) == {'particle', 'position', 'next_position', 'velocity',
                                        'pbest_id', 'pbest_position', 'pbest_mean', 'pbest_n',
                                        'pbest_std', 'samples', 'nbest', 'neighbourhood'}
    assert [t.id for t in a._tasks] == [CandidateId(0, 1)]


def test_off_gives_the_same_run_as_a_config_without_the_key():
    base = cfg(algorithm='pso_ocba', neighbourhood='ring', ocba_budget=4, population=12)
    d = base.to_dict()
    del d['confirm_runs']
    runs = []
    for c in (base, OptimiserConfig.from_dict(d)):
        agents, records = _swarm(c, {1}, 'inflate', 3, 5)
        runs.append((json.dumps([r for recs in records for r, _ in recs]),
                     json.dumps([a.state_dict() for a in agents])))
    assert runs[0] == runs[1]


def test_the_key_is_validated():
    assert experiment.load(None, [])['optimiser']['confirm_runs'] == 0
    assert experiment.load(None, ['optimiser.confirm_runs=2'])['optimiser']['confirm_runs'] == 2
    for bad, text in ((['optimiser.confirm_runs=-1'], '>= 0'),
                      (['optimiser.confirm_runs=1', 'optimiser.algorithm=gwo'], 'works with'),
                      (['optimiser.confirm_runs=1', 'optimiser.homogeneous=true'], 'homogeneous')):
        with pytest.raises(ValueError, match=text):
            experiment.load(None, bad)
    with pytest.raises(ValueError, match='confirm_runs'):
        dataclasses.replace(cfg(), algorithm='ba', confirm_runs=1).validate()


def _learners(confirm_runs, liars, lie, seed=3, robots=4):
    exp = experiment.load(None, [f'robots={robots}', f'seed={seed}', 'optimiser.population=8',
                                 'learning.iterations=4', 'learning.eval_s=1.0',
                                 'learning.randomise_s=0.256', 'learning.final_runs=4',
                                 'learning.final_eval_s=0.512', 'learning.pool_runs=3',
                                 'optimiser.neighbourhood=global',
                                 f'optimiser.confirm_runs={confirm_runs}',
                                 f'faults.liars={list(liars)}', f'faults.lie={lie}'])
    records: list[list[dict]] = [[] for _ in range(robots)]
    learners = [RobotLearner(experiment.learner_config(exp, k, 9),
                             on_iteration=records[k].append) for k in range(robots)]
    helpers.drive_learners(learners, 60000, PERIOD)
    assert all(lr.finished for lr in learners)
    return learners, records


@pytest.mark.parametrize('lie', faults.LIES)
def test_robot_learners_confirm_claims(lie):
    """The learner (ros and inprocess engines) drives the same rule: with confirmation a
    liar's claim is never an attractor on its word, the re-tests are in the records'
    evaluations and fitness samples; without, the liar is every honest attractor."""
    from sim_bridge.liars import attractor_counts
    _l, off = _learners(0, {1}, lie)
    _l, on = _learners(1, {1}, lie)
    count_off, count_on = attractor_counts(off, [1]), attractor_counts(on, [1])
    assert count_off['liar'] == count_off['on_its_word'] == count_off['total'] > 0
    assert count_on['on_its_word'] == 0 and count_on['confirm_evals'] > 0
    if lie == 'poison':
        assert count_on['liar'] == 0
    for robot in on:
        for rec in robot:
            extra = rec['confirm']['evaluations']
            assert len(rec['fitness_samples']) == 2 * 2 + extra or rec['iteration'] == 0


def test_the_batch_engine_confirms_claims_as_the_learners_do():
    from sim_bridge.batch import run_batch
    from sim_bridge.liars import attractor_counts
    counts = {}
    for cr in (0, 1):
        exp = experiment.load(None, ['robots=4', 'optimiser.population=8',
                                     'learning.iterations=4', 'learning.eval_s=1.0',
                                     'learning.final_runs=4', 'learning.final_eval_s=1.0',
                                     'optimiser.neighbourhood=global',
                                     f'optimiser.confirm_runs={cr}', 'faults.liars=[2]',
                                     'faults.lie=inflate'])
        [result] = run_batch([(exp, 4)], final_physics='batch')
        counts[cr] = attractor_counts(result.records, [2])
        its = [r for r in result.records[0] if r['type'] == 'iteration']
        assert [r['evaluations'] for r in its] == sorted(r['evaluations'] for r in its)
    assert counts[0]['on_its_word'] == counts[0]['liar'] == counts[0]['total'] > 0
    assert counts[1]['on_its_word'] == 0 and counts[1]['confirm_evals'] > 0
    assert counts[1]['evals'] == counts[0]['evals'] + counts[1]['confirm_evals']


@pytest.mark.parametrize('algorithm,neighbourhood', [('pso_nr', 'global'), ('pso_nr', 'ring'),
                                                     ('pso_ocba', 'global')])
@pytest.mark.parametrize('seed', [1, 2])
def test_honest_claims_are_adopted_after_confirmation(algorithm, neighbourhood, seed):
    config = cfg(algorithm=algorithm, neighbourhood=neighbourhood, confirm_runs=1,
                 ocba_budget=4, population=12)
    ppr = config.particles_per_robot
    _agents, records = _swarm(config, set(), 'inflate', 8, seed)
    foreign = 0
    for k, recs in enumerate(records):
        for rec, evaluated in recs:
            for part in rec['particles']:
                owner = claimant(part['nbest'][0], ppr)
                if owner != k:
                    foreign += 1
                    assert set(evaluated[CandidateId(*part['nbest'])]) - {owner}
    assert foreign > 0                      # neighbours do attract once confirmed
