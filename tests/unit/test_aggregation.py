"""The aggregation task of Pugh & Martinoli 2006, Sec. 6 (range and bearing, 26 weights)."""
from pathlib import Path

import numpy as np
import pytest

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.controller import centre_of_mass
from swarm_pso_node.learning.evaluation import EvaluationCycle

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'configs' / 'pugh2006_aggregation.yaml'


def test_centre_of_mass_is_in_the_robot_frame():
    # One robot 0.5 m ahead, one 0.3 m to the left: (0.25, 0.15); nobody: (0, 0).
    com = centre_of_mass(np.array([0.5, 0.3]), np.array([0.0, np.pi / 2]))
    assert com == pytest.approx([0.25, 0.15])
    assert centre_of_mass(np.zeros(0), np.zeros(0)).tolist() == [0.0, 0.0]


def test_fitness_is_robots_in_range_over_total_at_the_end():
    cycle = EvaluationCycle(8, 0.128, 0.0, 0.384, np.random.default_rng(0),
                            controller='aggregation', task='aggregation', n_robots=20)
    cycle.start(np.zeros(26))
    far, near = (np.zeros(0), np.zeros(0)), (np.full(5, 0.4), np.zeros(5))
    assert cycle.step(np.zeros(8), np.zeros(8), near)[2] is None
    assert cycle.step(np.zeros(8), np.zeros(8), near)[2] is None
    assert cycle.step(np.zeros(8), np.zeros(8), far)[2] == 0.0       # only the end counts
    cycle.start(np.zeros(26))
    for rab in (far, far, near):
        f = cycle.step(np.zeros(8), np.zeros(8), rab)[2]
    assert f == pytest.approx(5 / 20)


def test_the_paper_set_up_and_its_one_line_errors():
    exp = experiment.load(CONFIG)
    cfg = experiment.learner_config(exp, 0, 8)
    assert cfg.dimension == 26 and cfg.task == 'aggregation' and exp['robots'] == 20
    with pytest.raises(ValueError, match='go together'):
        experiment.load(CONFIG, ['controller.kind=recurrent'])
    with pytest.raises(ValueError, match='go together'):
        experiment.load(None, ['learning.task=aggregation'])
    with pytest.raises(ValueError, match='only the simulator provides'):
        experiment.load(CONFIG, ['world=hardware'])


def test_a_learned_aggregation_controller_beats_random_weights_in_the_same_final_test():
    from sim_bridge.analyse import final_test
    from sim_bridge.inprocess import run_in_process
    # The paper's set-up, shortened: 15 of its 100 iterations, 2 re-tests per pool member.
    exp = experiment.load(CONFIG, ['learning.iterations=15', 'learning.final_runs=0',
                                   'learning.pool_runs=2'])
    learners = run_in_process(exp)
    learned = learners[0].final_best[0]
    # The same final test for both: 40 runs of 10 s, every run from a random placement.
    kw = dict(profile='khepera', robots=20, side=2.0, runs=40, eval_s=10.0, randomise_s=0.0,
              scatter=True, seed=3, kind='aggregation', task='aggregation')
    ours = final_test(lambda run, rng: learned, **kw)
    rand = final_test(lambda run, rng: rng.uniform(-20, 20, len(learned)), **kw)
    # Measured (seeds 1, 2, 3 of the run): 0.37, 0.32, 0.31 vs 0.255 for random weights
    # (25 iterations: 0.30, 0.72, 0.31; learning aggregation is slow and noisy).
    assert ours.mean() > rand.mean() + 0.05, (ours.mean(), rand.mean())


def test_the_arena_re_places_the_robots_and_evaluations_start_on_it():
    from sim_bridge.arena import Arena, ArenaConfig
    from swarm_pso_node.learning.learner import RobotLearner
    with Arena(ArenaConfig(n_robots=3, profile='khepera', side=2.0, seed=1, scatter_every=5)) as arena:
        r = arena.reset()
        poses = [r.poses.copy()]
        for _ in range(10):
            arena.set_wheels(np.zeros((3, 2)))
            poses.append(arena.step().poses.copy())
    jumps = [k for k in range(1, 11) if np.abs(poses[k] - poses[k - 1]).max() > 1e-6]
    assert jumps == [5, 10]                      # standing still, moved only by re-placement
    exp = experiment.load(CONFIG, ['robots=3', 'optimiser.population=3', 'learning.iterations=2',
                                   'learning.barrier_timeout_s=1.0'])
    lr = RobotLearner(experiment.learner_config(exp, 0, 8))
    every = lr.config.scatter_steps
    assert every == 78 == lr.cycle.eval_steps   # 10 s of 128 ms
    started = []
    for step in range(400):
        fresh = lr.cycle.fresh and lr.phase == 'evaluating'
        lr.on_reading(step, step * 0.128, np.zeros(8), None, (np.zeros(0), np.zeros(0)))
        if fresh and not lr.cycle.fresh:
            started.append(step)
    assert started and all(s % every == 0 for s in started), started
