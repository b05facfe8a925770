"""The batch engine: vectorised physics, sensing, evaluation cycle and learning loop."""
from __future__ import annotations

import math

import numpy as np
import pytest

import helpers

from sim_bridge.arena import Arena, ArenaConfig
from sim_bridge.batch import ArenaSpec, BatchCycle, BatchWorld, check_supported, run_batch
from sim_bridge.batch.world import _VERLET_SKIN, DENSE_MAX_ROBOTS, OVERLAP_TOLERANCE
from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.evaluation import EvaluationCycle
from swarm_pso_node.learning.robot_profile import load_profile

KHEPERA = load_profile('khepera3')


def world(n: int, side: float = 1.0, arenas: int = 1, noise: float = 0.0, slip: float = 0.0,
          profile=KHEPERA, substeps: int = 2) -> BatchWorld:
    specs = [ArenaSpec(side, seed, noise, slip) for seed in range(arenas)]
    return BatchWorld(profile, n, specs, 0.128, substeps)


def overlap_and_penetration(w: BatchWorld) -> tuple[float, float]:
    r = w.profile.radius
    d = np.abs(w.pos[:, None] - w.pos[None, :])
    same = w.arena_of[:, None] == w.arena_of[None, :]
    np.fill_diagonal(same, False)
    overlap = float(np.max(np.where(same, 2 * r - d, -np.inf), initial=0.0))
    outside = np.maximum(np.abs(w.pos.real), np.abs(w.pos.imag)) - w.limit
    return overlap, float(outside.max())


# ---------------------------------------------------------------- evaluation cycle
@pytest.mark.parametrize('kind', ['recurrent', 'fan2017'])
def test_vectorised_cycle_equals_scalar_cycle(kind: str) -> None:
    """Same readings -> the same commands and fitness as EvaluationCycle (1e-12)."""
    rng = np.random.default_rng(4)
    rows, s, steps, randomise = 5, 9, 60, 7
    change = 0.5
    batch = BatchCycle(rows, s, change, kind)
    scalars = []
    for r in range(rows):
        weights = rng.uniform(-20, 20, batch.dim)
        cycle = EvaluationCycle(s, 0.128, 0.128 * randomise, 0.128 * (steps - randomise - r),
                                np.random.default_rng(r), change, kind)
        cycle.start(weights)
        scalars.append(cycle)
        batch.start([r], weights, np.asarray(cycle._random_wheels))
    results: list[float | None] = [None] * rows
    for t in range(steps):
        if t == randomise:
            batch.score(list(range(rows)))
        prox = rng.uniform(0, 1, (rows, s))
        true = np.clip(prox + rng.normal(0, 0.1, prox.shape), 0, 1)
        cmd = batch.step(prox, true)
        for r, cycle in enumerate(scalars):
            if cycle.active:
                left, right, f = cycle.step(prox[r], true[r])
                assert cmd[r] == pytest.approx((left, right), abs=1e-12)
                if f is not None:            # the scalar cycle ends: so does the row
                    results[r] = f
                    # 1e-10: sqrt(dv) magnifies the last bits of nearly equal wheel
                    # speeds (the two sum their weighted inputs in different orders).
                    assert batch.fitness(r) == pytest.approx(f, abs=1e-10)
                    batch.stop([r])
            else:
                assert tuple(cmd[r]) == (0.0, 0.0)          # a stopped row stands still
    assert all(f is not None for f in results)


def test_stopped_row_keeps_its_motor_state() -> None:
    batch = BatchCycle(2, 9, 0.25)
    batch.start([0], np.full(24, 5.0), np.array([1.0, 1.0]))
    for t in range(6):
        if t == 3:
            batch.score([0])
        cmd = batch.step(np.zeros((2, 9)), np.zeros((2, 9)))
        assert tuple(cmd[1]) == (0.0, 0.0)
    batch.stop([0])
    assert tuple(batch.step(np.zeros((2, 9)), np.zeros((2, 9)))[0]) == (0.0, 0.0)
    assert batch.motor[0, 0] > 0.5 and tuple(batch.motor[1]) == (0.0, 0.0)


# ---------------------------------------------------------------- sensing
@pytest.mark.parametrize('n, side, profile', [(4, 1.0, 'khepera3'), (6, 0.8, 'epuck'),
                                              (30, 2.0, 'khepera3')])
def test_sensing_equals_the_arena_analytic_model(n: int, side: float, profile: str) -> None:
    """Same poses -> the same true activations as Arena's analytic IR (dense and grid)."""
    arena = Arena(ArenaConfig(n_robots=n, profile=profile, side=side, seed=3))
    try:
        w = BatchWorld(arena.profile, n, [ArenaSpec(side, 3, 0.0, 0.0)], 0.128)
        rng = np.random.default_rng(0)
        for _ in range(20):
            arena.reset()
            poses = arena.sense().poses
            poses[:, 2] = rng.uniform(-math.pi, math.pi, n)
            arena.set_poses(poses)
            w.set_poses(poses)
            with np.errstate(divide='ignore', invalid='ignore'):
                _measured, true = w.sense()
            np.testing.assert_allclose(true, arena.sense().true_proximity, atol=1e-12)
    finally:
        arena.close()


def test_aggregation_cycle_equals_scalar_cycle() -> None:
    """Aggregation rows: the centre of mass as two more inputs, F = in range / total at the
    last step; the same commands and fitness as EvaluationCycle (1e-12)."""
    rng = np.random.default_rng(6)
    rows, s, steps, n_robots = 4, 8, 30, 20
    batch = BatchCycle(rows, s, 0.4, 'aggregation', n_robots=n_robots)
    scalars = []
    for r in range(rows):
        weights = rng.uniform(-20, 20, batch.dim)
        cycle = EvaluationCycle(s, 0.128, 0.0, 0.128 * (steps - r), np.random.default_rng(r),
                                0.4, 'aggregation', 'aggregation', n_robots)
        cycle.start(weights)
        scalars.append(cycle)
        batch.start([r], weights, np.asarray(cycle._random_wheels))
    batch.score(list(range(rows)))
    for _t in range(steps):
        prox = rng.uniform(0, 1, (rows, s))
        sensed = [(rng.uniform(0, 0.8, k), rng.uniform(-np.pi, np.pi, k))
                  for k in rng.integers(0, 6, rows)]
        from swarm_pso_node.learning.controller import centre_of_mass
        centre = np.array([centre_of_mass(*rb) for rb in sensed])
        count = np.array([len(rb[0]) for rb in sensed])
        cmd = batch.step(prox, prox, centre, count)
        for r, cycle in enumerate(scalars):
            if cycle.active:
                left, right, f = cycle.step(prox[r], prox[r], sensed[r])
                assert cmd[r] == pytest.approx((left, right), abs=1e-12)
                if f is not None:
                    # 1e-10: sqrt(dv) magnifies the last bits of nearly equal wheel
                    # speeds (the two sum their weighted inputs in different orders).
                    assert batch.fitness(r) == pytest.approx(f, abs=1e-10)
                    batch.stop([r])
    assert not any(c.active for c in scalars)


def test_range_and_bearing_matches_the_arena() -> None:
    """Same poses and seed: the centre of mass and the count of Arena.range_and_bearing."""
    from swarm_pso_node.learning.controller import centre_of_mass
    cfg = ArenaConfig(n_robots=12, side=2.0, seed=5, profile='khepera')
    arena = Arena(cfg)
    try:
        khepera = load_profile('khepera')
        w = BatchWorld(khepera, 12, [ArenaSpec(2.0, 5, 0.0, 0.0)], 0.128)
        np.testing.assert_allclose(w.poses, arena.sense().poses, atol=1e-12)
        for _ in range(3):                      # the noise streams stay aligned call by call
            centre, count = w.range_and_bearing()
            rab = arena.range_and_bearing()
            assert count.tolist() == [len(idx) for idx, _r, _b in rab]
            expect = np.array([centre_of_mass(r, b) for _i, r, b in rab])
            np.testing.assert_allclose(centre, expect, atol=1e-12)
        assert count.max() > 0
    finally:
        arena.close()


def test_aggregation_learns_with_a_fresh_placement_per_evaluation() -> None:
    exp = experiment.load(helpers.REPO_ROOT / 'configs' / 'pugh2006_aggregation.yaml',
                          ['robots=6', 'optimiser.population=6', 'learning.iterations=2',
                           'learning.final_runs=3', 'learning.pool_runs=1'])
    check_supported(exp)
    places = []
    real_place = BatchWorld.place
    try:
        BatchWorld.place = lambda self, k: (places.append(k), real_place(self, k))[1]
        result = run_batch([(exp, 1)], final_physics='batch')[0]
    finally:
        BatchWorld.place = real_place
    its = [r for r in result.records[0] if r['type'] == 'iteration']
    assert len(its) == 2 and len(result.best_position) == 26
    # one placement at the start, then one per evaluation slot (2 iterations x 2
    # evaluations, the pool re-test and the final test)
    assert len(places) >= 1 + 2 * 2 + 1
    for f in result.final_samples + [s for r in its for s in r['fitness_samples']]:
        assert 0.0 <= f <= 5 / 6 and abs(f * 6 - round(f * 6)) < 1e-9     # k of 6 robots


def test_placement_and_heterogeneity_match_the_arena() -> None:
    cfg = ArenaConfig(n_robots=4, seed=11, heterogeneity='offset', heterogeneity_sigma=0.1)
    arena = Arena(cfg)
    try:
        w = BatchWorld(KHEPERA, 4, [ArenaSpec(1.0, 11, 0.0, 0.0, 'offset', 0.1)], 0.128)
        np.testing.assert_allclose(w.poses, arena.sense().poses, atol=1e-12)
        np.testing.assert_allclose(w.offset, arena.sensor_offset)
    finally:
        arena.close()


@pytest.mark.parametrize('n,side', [(100, 2.5), (300, 4.0), (200, 2.2)])
def test_grid_placement_equals_the_all_pairs_placement(monkeypatch, n: int, side: float) -> None:
    """Large arenas test candidates against nearby robots only: the same poses (and the
    same error when the arena is too crowded) as testing every placed robot."""
    from sim_bridge.arena import placement

    def place(grid_above: int):
        monkeypatch.setattr(placement, '_GRID_ABOVE', grid_above)
        try:
            return placement.random_poses(np.random.default_rng(7), n, KHEPERA.radius, side,
                                          placement.PLACEMENT_GAP, placement.WALL_MARGIN)
        except ValueError as exc:
            return str(exc)
    grid, pairs = place(0), place(10 ** 9)
    if isinstance(pairs, str):
        assert grid == pairs
    else:
        assert np.array_equal(grid, pairs)


def test_noise_is_gaussian_and_measured_is_clipped() -> None:
    w = world(1, side=4.0, noise=0.05, slip=0.1)
    ir, slip = w.draw_noise(0, 5000)
    assert slip.std() == pytest.approx(0.1, rel=0.05) and slip.mean() == pytest.approx(1, abs=0.01)
    with np.errstate(divide='ignore', invalid='ignore'):
        samples = np.array([w.sense(ir[t])[0][0] for t in range(5000)])
    assert samples.min() >= 0.0
    # A lone robot reads 0; half the noise is clipped, the other half is |N(0, 0.05)|.
    assert np.mean(samples > 0) == pytest.approx(0.5, abs=0.03)
    assert np.mean(samples[samples > 0]) == pytest.approx(0.05 * math.sqrt(2 / math.pi), rel=0.05)


# ---------------------------------------------------------------- motion and contacts
def test_straight_drive_and_arc_follow_differential_drive() -> None:
    w = world(1, side=10.0)
    w.set_poses(np.array([[0.0, 0.0, 0.3]]))
    for _ in range(10):
        w.step(np.array([[1.0, 1.0]]))
    travelled = KHEPERA.max_speed * 1.28
    assert w.poses[0, :2] == pytest.approx([travelled * math.cos(0.3), travelled * math.sin(0.3)])
    w.set_poses(np.array([[0.0, 0.0, 0.0]]))
    for _ in range(10):
        w.step(np.array([[0.2, 0.6]]))
    v, omega = 0.4 * KHEPERA.max_speed, 0.4 * KHEPERA.max_speed / KHEPERA.wheel_base
    t = 1.28
    expected = [v / omega * math.sin(omega * t), v / omega * (1 - math.cos(omega * t))]
    assert w.poses[0, :2] == pytest.approx(expected, abs=1e-9)
    assert w.poses[0, 2] == pytest.approx(math.remainder(omega * t, 2 * math.pi))


def test_spin_in_place_stays_in_place() -> None:
    w = world(1)
    w.set_poses(np.array([[0.1, -0.2, 0.0]]))
    for _ in range(100):
        w.step(np.array([[-1.0, 1.0]]))
    assert w.poses[0, :2] == pytest.approx([0.1, -0.2], abs=1e-12)


@pytest.mark.parametrize('poses, wheels', [
    # three in a row pushing into the right wall, and one into a corner
    ([[0.1, 0.0, 0.0], [0.23, 0.0, 0.0], [0.36, 0.0, 0.0], [-0.3, -0.3, -2.356]], [[1, 1]] * 4),
    # head-on, and two pushing into each other at an angle next to a wall
    ([[-0.3, 0.0, 0.0], [0.3, 0.0, math.pi], [0.2, 0.4, 2.0], [0.0, 0.4, 0.5]], [[1, 1]] * 4),
    # four spinning and driving into the same corner
    ([[0.3, 0.3, 0.7], [0.15, 0.3, 0.6], [0.3, 0.15, 0.9], [0.1, 0.1, 0.8]], [[1, 0.8]] * 4),
])
def test_contacts_never_let_robots_into_walls_or_each_other(poses, wheels) -> None:
    """30 s at full speed: no robot in a wall, overlaps below the tolerance."""
    for substeps in (1, 2):
        w = world(4, substeps=substeps)
        w.set_poses(np.array(poses))
        worst_overlap = worst_wall = -1.0
        for _ in range(235):
            w.step(np.array(wheels, dtype=float))
            overlap, outside = overlap_and_penetration(w)
            worst_overlap, worst_wall = max(worst_overlap, overlap), max(worst_wall, outside)
        assert worst_wall <= 1e-12
        assert worst_overlap <= 2 * OVERLAP_TOLERANCE


@pytest.mark.parametrize('arenas, robots, side, steps', [(16, 4, 1.0, 400), (48, 5, 0.8, 1500)])
def test_random_controllers_in_many_arenas_stay_valid(arenas, robots, side, steps) -> None:
    """Random controllers crash into walls and each other (chains, corners): after every
    step no robot is in a wall and no two robots overlap (nor ever pass through)."""
    w = world(robots, side=side, arenas=arenas, noise=0.03, slip=0.1)
    cycle = BatchCycle(w.m, 9, 0.5)
    rng = np.random.default_rng(1)
    cycle.start(list(range(w.m)), rng.uniform(-20, 20, (w.m, 24)), rng.uniform(-1, 1, (w.m, 2)))
    worst = 0.0
    with np.errstate(divide='ignore', invalid='ignore'):
        for t in range(steps):
            if t == 10:
                cycle.score(list(range(w.m)))
            measured, true = w.sense(0.03 * rng.standard_normal((w.m, 9)))
            w.step(cycle.step(measured, true), rng.normal(1.0, 0.1, (w.m, 2)))
            overlap, outside = overlap_and_penetration(w)
            worst = max(worst, overlap)
            assert outside <= 1e-12
    assert worst <= 2 * OVERLAP_TOLERANCE


@pytest.mark.parametrize('chain', [
    [(0.44, -0.44), (0.33, -0.44), (0.25, -0.44), (-0.3, 0.3)],      # pushed into a corner
    [(-0.44, 0.44), (-0.44, 0.32), (-0.44, 0.21), (0.3, -0.3)],      # along a wall
    [(0.0, 0.0), (0.0, 0.0), (0.3, 0.3), (-0.3, -0.3)],              # coincident centres
])
def test_chains_at_walls_are_resolved_without_passing_through(chain) -> None:
    w = world(4)
    w.set_poses(np.array([[x, y, 0.0] for x, y in chain]))
    order = np.argsort(w.pos.real)
    w._resolve_contacts()
    overlap, outside = overlap_and_penetration(w)
    assert overlap <= 2 * OVERLAP_TOLERANCE and outside <= 1e-12
    if chain[0] != chain[1]:
        assert np.array_equal(np.argsort(w.pos.real), order)       # nobody jumped over


def drive(specs: list[ArenaSpec], n: int, steps: int) -> np.ndarray:
    """Poses after ``steps`` of random controllers in these arenas (one batch)."""
    w = BatchWorld(KHEPERA, n, specs, 0.128)
    cycle = BatchCycle(w.m, 9, 0.5)
    weights = np.concatenate([np.random.default_rng(s.seed).uniform(-20, 20, (n, 24)) for s in specs])
    cycle.start(list(range(w.m)), weights, np.zeros((w.m, 2)))
    cycle.score(list(range(w.m)))
    with np.errstate(divide='ignore', invalid='ignore'):
        for _ in range(steps):
            measured, true = w.sense()
            w.step(cycle.step(measured, true))
    return w.poses


def test_an_arena_moves_the_same_alone_and_in_a_batch() -> None:
    """Contacts of other arenas (more passes, more rounds) never touch this one."""
    specs = [ArenaSpec(0.8 + 0.05 * k, k, 0.0, 0.0) for k in range(12)]
    together = drive(specs, 5, 300)
    for k in (0, 3, 7, 11):
        alone = drive([specs[k]], 5, 300)
        assert np.array_equal(together[5 * k:5 * k + 5], alone), k


def test_grid_pairs_do_not_depend_on_when_the_list_was_built() -> None:
    """Above DENSE_MAX_ROBOTS the pairs come from a Verlet list, rebuilt once any robot
    of the batch has moved half the skin. A robot's contact pushes are summed in pair
    order, so the pairs and their order must be the same whenever the list was built:
    otherwise the other runs of a batch change this run's rounding (10-robot runs of
    ``scripts/liars`` differed between --workers 1 and 3)."""
    w = world(DENSE_MAX_ROBOTS + 4, side=0.8, arenas=3)
    assert not w.dense
    rng = np.random.default_rng(5)
    for _ in range(20):
        w._verlet = None
        w._pairs(w.reach)                                # the list, built here
        step = 0.2 * _VERLET_SKIN                        # |move| < half the skin: kept
        w.pos = w.pos + step * (rng.uniform(-1, 1, w.m) + 1j * rng.uniform(-1, 1, w.m))
        kept = w._pairs(w.reach)
        w._verlet = None
        rebuilt = w._pairs(w.reach)
        for x, y in zip(kept, rebuilt):
            assert np.array_equal(x, y)


@pytest.mark.parametrize('n', [200, 1000])
def test_large_arena_uses_the_grid_and_stays_valid(n: int) -> None:
    w = world(n, side=math.sqrt(n / 4))
    assert not w.dense
    cycle = BatchCycle(w.m, 9, 0.5)
    rng = np.random.default_rng(2)
    cycle.start(list(range(w.m)), rng.uniform(-20, 20, (w.m, 24)), rng.uniform(-1, 1, (w.m, 2)))
    cycle.score(list(range(w.m)))
    with np.errstate(divide='ignore', invalid='ignore'):
        for _ in range(50 if n < 500 else 10):
            measured, true = w.sense()
            w.step(cycle.step(measured, true))
    overlap, outside = overlap_and_penetration(w)
    assert overlap <= 2 * OVERLAP_TOLERANCE and outside <= 1e-12
    if n <= 200:
        # The grid's candidate pairs give exactly the readings of testing every pair.
        with np.errstate(divide='ignore', invalid='ignore'):
            grid = w.sense()[1]
            w.dense, (w.pair_a, w.pair_j) = True, np.nonzero(~np.eye(n, dtype=bool))
            assert np.array_equal(w.sense()[1], grid)


# ---------------------------------------------------------------- learning loop
def smoke(**sets) -> dict:
    overrides = [f'{k}={v}' for k, v in sets.items()]
    return experiment.load(helpers.REPO_ROOT / "configs" / "smoke.yaml", overrides)


def strip_wall_time(records: list[list[dict]]) -> list[list[dict]]:
    return [[{k: v for k, v in r.items() if k != 'wall_time'} for r in recs] for recs in records]


def test_batch_size_invariance_and_repeatability() -> None:
    """Run k of a batch of 64 gives the records it gives alone, every time."""
    exp = smoke(**{'learning.iterations': 4})
    batch = run_batch([(exp, s) for s in range(64)], final_physics='batch')
    for k in (0, 5, 17, 42, 63):
        alone = run_batch([(exp, k)], final_physics='batch')[0]
        assert strip_wall_time(batch[k].records) == strip_wall_time(alone.records), k
        assert batch[k].final_samples == alone.final_samples
    again = run_batch([(exp, 63)], final_physics='batch')[0]
    assert strip_wall_time(again.records) == strip_wall_time(alone.records)
    assert len({r.best_estimate for r in batch}) > 32          # the seeds differ


ALGORITHMS = ['pso', 'pso_nr', 'pso_rep', 'pso_ocba', 'ga_nr', 'ba', 'gwo']


def test_fan2017_network_learns_in_the_batch_engine() -> None:
    exp = smoke(**{'controller.kind': 'fan2017'})
    result = run_batch([(exp, 2)])[0]
    assert len(result.best_position) == 30
    assert len(result.final_samples) == 3 and all(0 <= f <= 1 for f in result.final_samples)


@pytest.mark.parametrize('algorithm', ALGORITHMS)
def test_every_algorithm_runs(algorithm: str) -> None:
    exp = smoke(**{'optimiser.algorithm': algorithm})
    result = run_batch([(exp, 1)], final_physics='batch')[0]
    iterations = [r for r in result.records[0] if r['type'] == 'iteration']
    assert len(iterations) == exp['learning']['iterations']
    assert result.records[0][-1]['type'] == 'final'
    assert len(result.final_samples) == exp['learning']['final_runs']
    assert all(0.0 <= f <= 1.0 for f in result.final_samples)


@pytest.mark.parametrize('algorithm', ['pso', 'ga_nr'])
def test_homogeneous_variants_evaluate_one_candidate(algorithm: str) -> None:
    exp = smoke(**{'optimiser.algorithm': algorithm, 'optimiser.homogeneous': 'true'})
    result = run_batch([(exp, 2)], final_physics='batch')[0]
    first = [[r for r in recs if r['type'] == 'iteration'][0] for recs in result.records]
    # Every robot's replica is the same optimiser: the same best after the same rounds.
    assert len({f['best_estimate'] for f in first}) == 1


@pytest.mark.parametrize('model, expect', [('ring', {1, 2}), ('global', {2}),
                                           ('closest_k', {1}), ('radius', None)])
def test_neighbourhoods_from_the_batch_poses(model: str, expect) -> None:
    exp = smoke(**{'optimiser.neighbourhood': model, 'learning.neighbourhood_k': 1,
                   'learning.neighbourhood_radius': 0.3})
    result = run_batch([(exp, 3)], final_physics='batch')[0]
    sizes = {len(r['neighbours']) for recs in result.records for r in recs
             if r['type'] == 'iteration'}
    if expect is None:
        assert sizes <= {0, 1, 2}
    else:
        assert sizes <= expect


def test_arena_sizes_share_a_batch_and_robot_counts_are_grouped() -> None:
    small, wide = smoke(), smoke(**{'arena.side': 1.6, 'learning.eval_s': 3.0})
    larger = smoke(robots=5, **{'arena.side': 1.5})
    results = run_batch([(small, 1), (larger, 1), (wide, 2)], final_physics='batch')
    assert [len(r.records) for r in results] == [3, 5, 3]
    for exp, seed, result in ((larger, 1, results[1]), (wide, 2, results[2])):
        alone = run_batch([(exp, seed)], final_physics='batch')[0]
        assert strip_wall_time(alone.records) == strip_wall_time(result.records)


def test_final_test_in_pybullet_by_default() -> None:
    result = run_batch([(smoke(), 1)])[0]
    assert result.final_physics == 'pybullet'
    assert len(result.final_samples) == len(result.final_samples_batch) == 3
    assert result.final_samples != result.final_samples_batch


def test_final_pool_is_re_tested_before_the_final_test() -> None:
    exp = smoke(**{'learning.pool_size': 3, 'learning.pool_runs': 2})
    result = run_batch([(exp, 4)], final_physics='batch')[0]
    finals = [recs[-1] for recs in result.records]
    assert {f['selection'] for f in finals} == {'retest'}
    pool = finals[0]['pool']
    assert len(pool) == 3 and all(c['retest_runs'] == 2 for c in pool)
    chosen = max(pool, key=lambda c: c['retest_mean'])
    assert finals[0]['best_retest_mean'] == chosen['retest_mean']
    # 3 candidates x 2 runs, each on the two robots other than its claimant
    assert sum(len(v) for f in finals for v in f['pool_samples'].values()) == 6
    for f in finals:
        assert all(pool[int(j)]['robot'] != f['robot'] and len(v) == 1
                   for j, v in f['pool_samples'].items())
    assert finals[0]['in_run_best']['estimate'] == pool[0]['estimate']
    none = run_batch([(smoke(**{'learning.pool_runs': 0}), 4)], final_physics='batch')[0]
    assert none.records[0][-1]['selection'] == 'estimate'


def test_unsupported_experiments_are_one_line_errors() -> None:
    with pytest.raises(ValueError, match='needs --engine ros'):
        check_supported(smoke(world='hardware'))
    with pytest.raises(ValueError, match='synchronous rounds'):
        run_batch([(smoke(**{'learning.sync': 'async'}), 1)])
    with pytest.raises(ValueError, match='final_physics'):
        run_batch([(smoke(), 1)], final_physics='webots')


def test_worker_processes_give_the_same_records() -> None:
    items = [(smoke(), s) for s in range(6)]
    one = run_batch(items, final_physics='batch')
    two = run_batch(items, final_physics='batch', workers=2)
    assert [strip_wall_time(r.records) for r in one] == [strip_wall_time(r.records) for r in two]
    with pytest.raises(ValueError, match='workers'):
        run_batch(items, workers=0)


# ---------------------------------------------------------------- transfer
REALITY = {'sensor_noise': 0.1, 'wheel_slip': 0.2, 'heterogeneity': 'scale',
           'heterogeneity_sigma': 0.3}


def test_transfer_changes_the_world_after_its_iteration(monkeypatch) -> None:
    """Before the transfer: the records of a run without one; after: the new world's
    heterogeneity and noise; the final test in the new world."""
    sets = {'learning.iterations': 4, 'learning.final_runs': 2}
    plain = run_batch([(smoke(**sets), 3)], final_physics='batch')[0]
    moved = smoke(**sets, **{'transfer.iteration': 2}, **{f'transfer.{k}': v for k, v in REALITY.items()})
    seen = []
    real_reconfigure = BatchWorld.reconfigure
    monkeypatch.setattr(BatchWorld, 'reconfigure',
                        lambda self, k, spec: (seen.append(spec), real_reconfigure(self, k, spec)))
    tested = []
    monkeypatch.setattr('sim_bridge.batch.runner.reference_final_test',
                        lambda exp, weights: tested.append(exp['arena']) or [0.5, 0.5])
    result = run_batch([(moved, 3)])[0]
    its = lambda r: [x for x in r.records[0] if x['type'] == 'iteration']   # noqa: E731
    before = [{k: v for k, v in x.items() if k not in ('wall_time', 'transferred')}
              for x in its(result)[:2]]
    assert before == [{k: v for k, v in x.items() if k != 'wall_time'} for x in its(plain)[:2]]
    assert [x['transferred'] for x in its(result)] == [False, False, True, True]
    assert its(result)[2]['fitness_samples'] != its(plain)[2]['fitness_samples']
    assert len(seen) == 1 and (seen[0].sensor_noise, seen[0].wheel_slip, seen[0].heterogeneity,
                               seen[0].heterogeneity_sigma) == tuple(REALITY.values())
    assert tested and all(tested[0][k] == v for k, v in REALITY.items())


def test_reconfigured_heterogeneity_is_the_new_worlds_own() -> None:
    w = world(3, arenas=2)
    w.reconfigure(1, ArenaSpec(1.0, 1, 0.1, 0.2, 'offset', 0.2))
    fresh = BatchWorld(KHEPERA, 3, [ArenaSpec(1.0, 1, 0.1, 0.2, 'offset', 0.2)], 0.128, 2)
    assert np.array_equal(w.offset[3:], fresh.offset) and not w.offset[:3].any()
    assert w.biased
    with pytest.raises(ValueError, match='keeps the arena side'):
        w.reconfigure(0, ArenaSpec(2.0, 0, 0.0, 0.0))


def test_transfer_is_checked_and_other_engines_refuse_it() -> None:
    with pytest.raises(ValueError, match='transfer.iteration must be <= learning.iterations'):
        smoke(**{'transfer.iteration': 9})
    from sim_bridge.inprocess import run_in_process
    with pytest.raises(ValueError, match='transfer.iteration needs the batch engine'):
        run_in_process(smoke(**{'transfer.iteration': 1}))


def test_the_bench_extrapolates_a_partial_run_to_the_full_runs_simulated_time() -> None:
    """bench_batch's paper rows: 2 of 4 iterations measured, the estimated simulated time
    of the full run is that of a real 4-iteration run (pso_nr's first iteration is
    shorter: it re-tests no personal bests)."""
    from swarm_bringup.bench_batch import bench_paper
    sets = ['robots=2', 'optimiser.population=4', 'learning.eval_s=1.0',
            'learning.randomise_s=0.5', 'learning.iterations=4', 'learning.final_runs=0',
            'learning.pool_runs=0', 'batch.backend=numpy']
    row = bench_paper('test', 'configs/dimario_table1.yaml', sets, 1, 2, 3, pybullet=False)
    full = experiment.load(helpers.REPO_ROOT / 'configs' / 'dimario_table1.yaml', sets)
    real = run_batch([(full, 1)], final_physics='batch')[0].sim_time_s
    assert row['iterations'] == 2 and row['full_iterations'] == 4
    assert row['full_sim_s'] == pytest.approx(real, rel=1e-9)
