"""Unit tests of the per-robot optimisers and the function-swarm driver (fast)."""
from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

from swarm_pso_node.learning.benchmarks import NoisyBenchmark
from swarm_pso_node.learning.optimisers import ALGORITHMS, make_agent
from swarm_pso_node.learning.optimisers.base import OptimiserConfig
from swarm_pso_node.learning.optimisers.pso import pso_velocity_update
from swarm_pso_node.learning.protocol import CandidateId, CandidateReport, ShareMessage
from swarm_pso_node.learning.stats import RunningStats
from swarm_pso_node.learning.swarm_driver import exchange, run_function_swarm

SPHERE5 = NoisyBenchmark('sphere', 5)


def cfg(**kw) -> OptimiserConfig:
    base = dict(algorithm='pso', dim=5, n_robots=4, population=8, w=0.6, vmax=5.12,
                init_low=-5.12, init_high=5.12, bounds_low=-5.12, bounds_high=5.12)
    base.update(kw)
    return OptimiserConfig(**base)


def run_iteration(agent, fitness, rng, inbox_of=lambda msg: []):
    """Drive one agent alone through rounds until its iteration ends; returns #rounds."""
    rounds = 0
    while True:
        rounds += 1
        while (t := agent.next_task()) is not None:
            agent.tell(t, fitness(t.position, rng))
        msg = agent.share()
        if agent.absorb(inbox_of(msg)):
            return rounds


def test_registry_names_and_unknown():
    assert set(ALGORITHMS) == {'pso', 'pso_nr', 'pso_rep', 'pso_ocba', 'pso_ocba_central',
                               'ga_nr', 'ba', 'gwo'}
    with pytest.raises(ValueError, match='must be one of'):      # the schema's choices
        make_agent(cfg(algorithm='nope'), 0, np.random.default_rng(0))
    with pytest.raises(ValueError):
        make_agent(cfg(bounds_low=1.0, bounds_high=None), 0, np.random.default_rng(0))
    with pytest.raises(ValueError, match='n_robots must be 1'):
        make_agent(cfg(algorithm='pso_ocba_central'), 0, np.random.default_rng(0))


def test_eq2_update_matches_hand_computation_and_clamp():
    c = cfg(w=0.7, pw=1.5, nw=2.5, vmax=0.3, bounds_low=None, bounds_high=None)
    rng = np.random.default_rng(3)
    x, v, pb, nb = (np.random.default_rng(i).normal(size=(3, 5)) for i in range(4))
    x2, v2 = pso_velocity_update(x, v, pb, nb, c, np.random.default_rng(7))
    r = np.random.default_rng(7)
    r1, r2 = r.random((3, 5)), r.random((3, 5))
    expect_v = np.clip(0.7 * v + 1.5 * r1 * (pb - x) + 2.5 * r2 * (nb - x), -0.3, 0.3)
    np.testing.assert_allclose(v2, expect_v)
    np.testing.assert_allclose(x2, x + expect_v)
    assert np.all(np.abs(v2) <= 0.3) and np.any(np.abs(v2) == 0.3)
    del rng


def test_pugh_velocity_form_puts_the_inertia_on_the_whole_sum():
    c = cfg(w=0.6, pw=2.0, nw=2.0, vmax=100.0, velocity_form='pugh')
    x, v, pb, nb = (np.random.default_rng(i).normal(size=(3, 5)) for i in range(4))
    x2, v2 = pso_velocity_update(x, v, pb, nb, c, np.random.default_rng(7))
    r = np.random.default_rng(7)
    r1, r2 = r.random((3, 5)), r.random((3, 5))
    expect_v = 0.6 * (v + 2.0 * r1 * (pb - x) + 2.0 * r2 * (nb - x))     # Pugh 2006, Sec. 2
    np.testing.assert_allclose(v2, expect_v)
    np.testing.assert_allclose(x2, np.clip(x + expect_v, -5.12, 5.12))


def test_ga_mutation_is_uniform_in_the_configured_range():
    c = cfg(algorithm='ga_nr', n_robots=1, population=40, ga_crossover=0.0, ga_mutation=1.0,
            ga_mutation_range=0.5, bounds_low=None, bounds_high=None, neighbourhood='global')
    a = make_agent(c, 0, np.random.default_rng(2))
    run_iteration(a, lambda x, rng: -float(np.sum(x ** 2)), np.random.default_rng(3))
    parents = [a.book[cid].position for cid, kept in zip(a.ids, a.record()['particles']) if kept['kept']]
    children = [a.x[j] for j, p in enumerate(a.record()['particles']) if not p['kept']]
    # Each child is a parent plus U[-0.5, 0.5] in every gene (mutation probability 1).
    for child in children:
        d = np.min([np.max(np.abs(child - p)) for p in parents])
        assert d <= 0.5
    assert len(children) == 20


def test_ga_roulette_is_proportional_to_performance():
    from swarm_pso_node.learning.optimisers.ga import roulette
    rng = np.random.default_rng(0)
    draws = np.bincount([roulette(np.array([0.1, 0.3, 0.6]), rng) for _ in range(20000)], minlength=3)
    np.testing.assert_allclose(draws / 20000, [0.1, 0.3, 0.6], atol=0.015)


def test_ba_printed_sign_repels_and_the_default_attracts():
    def distances(attraction):
        c = cfg(algorithm='ba', n_robots=1, population=10, ba_attraction=attraction,
                ba_pulse_rate=1.0, vmax=1e6, bounds_low=None, bounds_high=None,
                neighbourhood='global')
        a = make_agent(c, 0, np.random.default_rng(4))
        before = a.x.copy()
        run_iteration(a, lambda x, rng: -float(np.sum(x ** 2)), np.random.default_rng(5))
        # First move from v = 0: x' = x + (x* - x) f, f in [0, 2] (or (x - x*) f, printed).
        return (np.linalg.norm(before - a.gbest_pos, axis=1),
                np.linalg.norm(a.proposal - a.gbest_pos, axis=1))
    old, new = distances('toward')
    assert np.all(new <= old + 1e-12)
    old, new = distances('printed')
    assert np.all(new >= old - 1e-12) and np.any(new > old)


def test_gwo_a_goes_from_a0_to_zero_over_gwo_iterations():
    c = cfg(algorithm='gwo', n_robots=1, population=4, gwo_a0=1.5, gwo_iterations=4,
            neighbourhood='global')
    a = make_agent(c, 0, np.random.default_rng(0))
    values = []
    for _ in range(6):
        run_iteration(a, lambda x, rng: -float(np.sum(x ** 2)), np.random.default_rng(1))
        values.append(a.record()['a'])
    assert values == pytest.approx([1.5, 1.125, 0.75, 0.375, 0.0, 0.0])


def test_init_ranges_and_agent_step_uses_eq2():
    c = cfg(init_low=-20.0, init_high=20.0, vmax=20.0, bounds_low=None, bounds_high=None,
            n_robots=1, neighbourhood='global', population=6)
    a = make_agent(c, 0, np.random.default_rng(11))
    assert a.x.shape == (6, 5) and np.all(np.abs(a.x) <= 20) and np.all(np.abs(a.v) <= 20)
    assert a.x.min() < -5 and a.x.max() > 5                      # spread over the range
    # Replay: same generator -> same init, then the step equals Eq. 2 with the pbest/nbest.
    rng = np.random.default_rng(11)
    x0, v0 = rng.uniform(-20, 20, (6, 5)), rng.uniform(-20, 20, (6, 5))
    np.testing.assert_array_equal(a.x, x0)
    f = lambda x, _: -float(np.sum(x ** 2))
    run_iteration(a, f, None)
    vals = np.array([f(x, None) for x in x0])
    nb = x0[int(np.argmax(vals))]
    r1, r2 = rng.random((6, 5)), rng.random((6, 5))
    v1 = np.clip(0.6 * v0 + 2 * r1 * (x0 - x0) + 2 * r2 * (nb - x0), -20, 20)
    np.testing.assert_allclose(a.x, x0 + v1)


def test_pso_nr_pbest_mean_is_mean_of_all_its_samples():
    c = cfg(algorithm='pso_nr', n_robots=1, population=3, neighbourhood='global', reevaluations=2)
    a = make_agent(c, 0, np.random.default_rng(0))
    told: dict[CandidateId, list[float]] = {}
    rng = np.random.default_rng(1)
    counts = []
    for _ in range(6):
        n = 0
        while (t := a.next_task()) is not None:
            f = -float(np.sum(t.position ** 2)) + rng.normal(0, 5.0)
            told.setdefault(t.id, []).append(f)
            a.tell(t, f)
            n += 1
        counts.append(n)
        a.absorb([a.share()][:0])
        for j, cid in enumerate(a.pbest_id):
            st = a.merged(cid)
            assert st.n == len(told[cid])
            assert st.mean == pytest.approx(np.mean(told[cid]), abs=1e-12)
            assert st.std == pytest.approx(np.std(told[cid], ddof=1) if st.n > 1 else 0.0, abs=1e-9)
    assert counts == [3] + [9] * 5           # iteration 0 has no re-evaluations
    rec = a.record()
    json.dumps(rec)
    assert {'position', 'pbest_position', 'pbest_mean', 'pbest_n', 'pbest_std', 'samples'} <= set(
        rec['particles'][0])


def test_pso_rep_averages_k_samples():
    c = cfg(algorithm='pso_rep', rep_k=4, n_robots=1, population=2, neighbourhood='global')
    a = make_agent(c, 0, np.random.default_rng(0))
    tasks = []
    while (t := a.next_task()) is not None:
        tasks.append(t.id)
        a.tell(t, float(len(tasks)))
    assert tasks == [CandidateId(0, 0)] * 4 + [CandidateId(1, 0)] * 4
    a.absorb([])
    assert a.merged(a.pbest_id[0]).mean == pytest.approx(2.5)


def _msg(sender, it, reports, rnd=0):
    return ShareMessage(f'robot_{sender}', sender, 0, it, rnd, False, reports)


def _stats(*xs):
    s = RunningStats()
    s.extend(xs)
    return s


def test_pugh_rule_keeps_attractor_unless_neighbour_beats_own_best():
    c = cfg(n_robots=3, population=3, neighbourhood='global', pugh_rule=True)
    a = make_agent(c, 0, np.random.default_rng(0))           # holds particle 0
    far = np.full(5, 3.0)
    near = np.full(5, -1.0)
    # Iteration 0: own sample 0.0; neighbour 1 worse (-1) -> first attractor = best other.
    a.tell(a.next_task(), 0.0)
    a.absorb([_msg(1, 0, [CandidateReport(CandidateId(1, 0), far, _stats(-1.0), True)])])
    assert a.attractor_id[0] == CandidateId(1, 0)
    # Iteration 1: worse own sample -> pbest stays (0, 0) at 0.0. Neighbour 2 at -0.5:
    # better than the attractor's -1 but not than the own best 0.0 -> attractor kept.
    a.tell(a.next_task(), -5.0)
    a.absorb([_msg(2, 1, [CandidateReport(CandidateId(2, 1), near, _stats(-0.5), True)])])
    assert a.pbest_id[0] == CandidateId(0, 0)
    assert a.attractor_id[0] == CandidateId(1, 0)
    np.testing.assert_array_equal(a.attractor_pos[0], far)
    # Iteration 2: neighbour 2 now beats the own best -> replaces the attractor.
    a.tell(a.next_task(), -5.0)
    a.absorb([_msg(2, 2, [CandidateReport(CandidateId(2, 2), near, _stats(0.5), True)])])
    assert a.attractor_id[0] == CandidateId(2, 2)
    # Without the rule the particle's own better best would be the neighbourhood best.
    b = make_agent(dataclasses.replace(c, pugh_rule=False), 0, np.random.default_rng(0))
    b.tell(b.next_task(), 0.0)
    b.absorb([_msg(1, 0, [CandidateReport(CandidateId(1, 0), far, _stats(-1.0), True)])])
    assert b.record()['particles'][0]['nbest'] == [0, 0]


def test_ring_mode_restricts_to_ring_particles():
    c = cfg(n_robots=2, population=8, neighbourhood='ring')        # robot 0: particles 0..3
    a = make_agent(c, 0, np.random.default_rng(0))
    while (t := a.next_task()) is not None:
        a.tell(t, -10.0)
    # Particle 6 (robot 1) is great but adjacent to none of 0..3 (ring of 8: 7 and 4 are).
    good = CandidateReport(CandidateId(6, 0), np.zeros(5), _stats(100.0), True)
    ok = CandidateReport(CandidateId(7, 0), np.ones(5), _stats(1.0), True)
    a.absorb([_msg(1, 0, [good, ok])])
    nb = {p['particle']: tuple(p['nbest']) for p in a.record()['particles']}
    assert nb[0] == (7, 0) and nb[3] != (6, 0) and all(v != (6, 0) for v in nb.values())


@pytest.mark.parametrize('algorithm', ['pso', 'pso_nr'])
def test_own_particles_are_neighbours_unless_kept_apart(algorithm):
    c = cfg(algorithm=algorithm, n_robots=2, population=8, neighbourhood='global')  # 0..3 own
    heard = [CandidateReport(CandidateId(5, 0), np.ones(5), _stats(1.0), True)]

    def attractors(config) -> dict[int, tuple]:
        a = make_agent(config, 0, np.random.default_rng(0))
        for value in (10.0, -10.0, -10.0, -10.0):          # own particle 0 is the best of all
            a.tell(a.next_task(), value)
        assert a.next_task() is None
        a.absorb([_msg(1, 0, heard)])
        return {p['particle']: (tuple(p['nbest']), p['neighbourhood'])
                for p in a.record()['particles']}

    together = attractors(c)
    assert all(nb == ((0, 0), 5) for nb in together.values())      # 4 own + 1 heard
    apart = attractors(dataclasses.replace(c, own_particles_neighbours=False))
    assert apart[0] == ((0, 0), 2)                                  # itself beats the heard one
    assert all(apart[p] == ((5, 0), 2) for p in (1, 2, 3))         # itself and the heard one


def test_ocba_budget_and_rounds_equal_for_all_robots():
    c = cfg(algorithm='pso_ocba', n_robots=3, population=6, neighbourhood='global',
            ocba_n0=2, ocba_delta=3, ocba_budget=10)
    agents = []
    res = run_function_swarm(c, SPHERE5.fitness, 4, seed=5, agents_out=agents)
    ppr = c.particles_per_robot
    assert res['rounds'] == [1 + 3] * 4                       # 1 + ceil(8 / 3)
    assert all(a.evaluations == 4 * 10 * ppr for a in agents)
    evals = [h['evaluations'] for h in res['history']]
    assert np.all(np.diff([0] + evals) == 10 * c.particles_total)
    # Some robot sampled a neighbour's candidate.
    assert any(c.particle not in a.particles and a.own_stats(c).n > 0 for a in agents for c in a.book)


def test_ocba_central_budget():
    c = cfg(algorithm='pso_ocba_central', n_robots=1, population=6, neighbourhood='global',
            ocba_budget=6, ocba_delta=4)
    agents = []
    res = run_function_swarm(c, SPHERE5.fitness, 3, seed=1, agents_out=agents)
    assert agents[0].evaluations == 3 * 6 * 6 and res['rounds'] == [1, 1, 1]


def test_duplicate_messages_are_idempotent():
    def dup(i, m):
        return [m, copy.deepcopy(m), m]
    for alg in ('pso_nr', 'pso_ocba'):
        c = cfg(algorithm=alg, neighbourhood='global', ocba_budget=6)
        once = run_function_swarm(c, SPHERE5.fitness, 5, seed=2)
        thrice = run_function_swarm(c, SPHERE5.fitness, 5, seed=2, transform=dup)
        assert once['history'] == thrice['history']


def test_lying_neighbour_is_dropped():
    def lie(i, m):
        if i != 1:
            return [m]
        bad = copy.deepcopy(m)
        bad.reports[0].position = np.full(5, np.nan)
        short = copy.deepcopy(m)
        short.reports[0].position = np.zeros(3)
        big = copy.deepcopy(m)
        big.reports[0].stats = RunningStats(1, float('nan'), 0.0)
        return [bad, short, big]
    c = cfg(algorithm='pso_nr', neighbourhood='global')
    res = run_function_swarm(c, SPHERE5.fitness, 3, seed=2, transform=lie)
    assert res['rejected'] == 9
    # The agent's own check drops them too (when a driver forgets to validate).
    a = make_agent(c, 0, np.random.default_rng(0))
    while (t := a.next_task()) is not None:
        a.tell(t, -1.0)
    m = _msg(1, 0, [CandidateReport(CandidateId(2, 0), np.full(5, np.nan), _stats(5.0), True)])
    a.absorb([m])
    assert a.rejected == 1 and all(np.isfinite(a.x).ravel())
    assert a.record()['neighbours'] == []


def test_dead_neighbours_and_lost_messages_still_advance():
    c = cfg(algorithm='pso_ocba', neighbourhood='ring', ocba_budget=6)
    res = run_function_swarm(c, SPHERE5.fitness, 4, seed=3, alive=[True, False, True, True],
                             true_fitness=SPHERE5.true_value)
    assert len(res['history']) == 4
    lossy = run_function_swarm(cfg(algorithm='pso_nr'), SPHERE5.fitness, 4, seed=3,
                               transform=lambda i, m: [] if (i + m.iteration) % 2 else [m])
    assert len(lossy['history']) == 4
    for alg in ALGORITHMS:                 # an isolated robot (empty inboxes) just goes on
        n = 1 if alg == 'pso_ocba_central' else 4
        a = make_agent(cfg(algorithm=alg, n_robots=n, ocba_budget=4), 0, np.random.default_rng(0))
        for _ in range(3):
            run_iteration(a, SPHERE5.fitness, np.random.default_rng(1))
        assert a.iteration == 3


@pytest.mark.parametrize('alg', sorted(ALGORITHMS) + ['homogeneous_pso', 'homogeneous_ga_nr'])
def test_state_round_trip_continues_exactly(alg):
    homo = alg.startswith('homogeneous_')
    name = alg.removeprefix('homogeneous_')
    n = 1 if name == 'pso_ocba_central' else 3
    c = cfg(algorithm=name, n_robots=n, population=6, ocba_budget=5, homogeneous=homo,
            shared_seed=9 if homo else None, neighbourhood='global' if homo else 'ring')
    fit = lambda x, r: -float(np.sum(x ** 2)) + r.normal(0, 0.5)
    a = make_agent(c, 0, np.random.default_rng(4))
    r1 = np.random.default_rng(8)
    for _ in range(2):
        run_iteration(a, fit, r1)
    # Stop in the middle of a round: one evaluation told, the rest pending.
    t = a.next_task()
    a.tell(t, fit(t.position, r1))
    state = json.loads(json.dumps(a.state_dict()))
    b = make_agent(c, 0, np.random.default_rng(12345))
    b.load_state_dict(state)
    r2 = copy.deepcopy(r1)
    for agent, r in ((a, r1), (b, r2)):
        while (t := agent.next_task()) is not None:
            agent.tell(t, fit(t.position, r))
        agent.absorb([])
        for _ in range(2):
            run_iteration(agent, fit, r)
    assert json.dumps(a.state_dict()) == json.dumps(b.state_dict())
    assert json.dumps(a.record()) == json.dumps(b.record())
    with pytest.raises(ValueError):
        make_agent(dataclasses.replace(c, dim=4), 0, np.random.default_rng(0)).load_state_dict(state)


@pytest.mark.parametrize('alg', sorted(ALGORITHMS))
def test_every_algorithm_improves_on_sphere(alg):
    n = 1 if alg == 'pso_ocba_central' else 4
    c = cfg(algorithm=alg, n_robots=n, population=12, neighbourhood='global',
            ocba_budget=4, gwo_iterations=15)
    res = run_function_swarm(c, NoisyBenchmark('sphere', 5, sigma=0.01).fitness, 15, seed=7,
                             true_fitness=SPHERE5.true_value)
    first, last = res['history'][0]['best_true'], res['history'][-1]['best_true']
    assert last < 0.5 * first, (first, last)


def test_determinism_same_seed_same_run():
    c = cfg(algorithm='pso_ocba', neighbourhood='closest_k')
    a = run_function_swarm(c, NoisyBenchmark('sphere', 5, sigma=0.1).fitness, 3, seed=4)
    b = run_function_swarm(c, NoisyBenchmark('sphere', 5, sigma=0.1).fitness, 3, seed=4)
    assert a['history'] == b['history']


@pytest.mark.parametrize('alg', ['pso', 'ga_nr', 'pso_nr'])
def test_homogeneous_replicas_identical(alg):
    c = cfg(algorithm=alg, n_robots=3, population=5, homogeneous=True, neighbourhood='ring')
    agents = []
    res = run_function_swarm(c, NoisyBenchmark('sphere', 5, sigma=0.05).fitness, 2, seed=3,
                             agents_out=agents)
    states = [a.replica.state_dict() for a in agents]
    assert states[0] == states[1] == states[2]
    # One candidate per round; every robot evaluated every candidate once.
    assert all(a.evaluations == sum(res['rounds']) for a in agents)
    assert res['rounds'][0] == 5
    rec = agents[0].record()
    assert all(len(s) == 3 for s in rec['group_samples'])
    # The replica is told the group mean.
    assert np.isfinite(rec['particles'][0]['pbest_mean'])


def test_exchange_routes_by_neighbourhood():
    m = {i: [_msg(i, 0, [])] for i in range(4)}
    inbox = exchange(m, {0: [1, 3], 1: [0], 2: [], 3: [2]})
    assert [x.sender_index for x in inbox[0]] == [1, 3]
    assert inbox[2] == []
    del m[3]                                       # dead robot: nothing arrives from it
    assert [x.sender_index for x in exchange(m, {0: [1, 3]}, receivers=[0])[0]] == [1]
