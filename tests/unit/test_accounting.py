"""Accounting of a run (issue 21): the in-run best counts only own and confirmed
estimates and says so; a final test of robots that disagreed is reported per choice;
flood senders are only senders whose messages authenticated."""
from __future__ import annotations

import json
import math

import pytest

from swarm_pso_node.intake import FLOOD_PER_STEP, Intake
from swarm_pso_node.learning import final_choice
from swarm_pso_node.learning.results import fitness_marks

EXP = {'learning': {'pool_size': 0, 'pool_runs': 2, 'final_eval_s': 20.0}}
HONEST, LIE, POISON = [0.1] * 3, [0.7] * 3, [0.0] * 3


def iteration(robot: str, it: int, pbests: list[tuple[float, list[float]]],
              epoch: int = 0) -> dict:
    return {'type': 'iteration', 'robot': robot, 'iteration': it, 'epoch': epoch,
            'best_estimate': max(m for m, _ in pbests),
            'particles': [{'pbest_mean': m, 'pbest_n': 3, 'pbest_position': p}
                          for m, p in pbests]}


def final(robot: str, pool: list[dict], tested: list[float], samples: list[float],
          claimed: float) -> dict:
    return {'type': 'final', 'robot': robot, 'best_position': tested, 'samples': samples,
            'best_fitness_estimate': 0.5, 'selection': 'retest', 'pool': pool,
            'pool_index': 0, 'in_run_best': {'estimate': claimed, 'samples': 3,
                                             'position': POISON}}


# robot_1 claims 1.0 for the poison (nobody confirms it: re-tested at 0); robot_0's
# candidate is confirmed at 0.4 by the others.
POOL = [{'id': [1, 0], 'robot': 'robot_1', 'position': POISON, 'estimate': 1.0,
         'estimate_samples': 3, 'retest_mean': None, 'retest_runs': 0, 'retest_by': []},
        {'id': [0, 0], 'robot': 'robot_0', 'position': HONEST, 'estimate': 0.45,
         'estimate_samples': 3, 'retest_mean': 0.4, 'retest_runs': 2,
         'retest_by': ['robot_1', 'robot_2']}]


def test_in_run_best_counts_own_and_confirmed_estimates_and_names_them() -> None:
    iterations = [iteration('robot_0', 4, [(0.45, HONEST)]),
                  iteration('robot_1', 4, [(0.30, LIE)]),      # its own optimiser: honest
                  iteration('robot_1', 3, [(0.90, LIE)]),      # older: not the end of learning
                  iteration('robot_2', 4, [(0.20, [0.2] * 3)])]
    finals = [final(f'robot_{k}', POOL, HONEST, [0.3, 0.5], claimed=1.0) for k in range(3)]
    _selected, best = final_choice.selection(finals, iterations, EXP)
    assert best['estimate'] == 0.45 and best['counted'] == 'own' and best['robot'] == 'robot_0'
    assert best['position'] == HONEST
    assert best['counts'] == 'own and confirmed estimates' and 'confirmed' in best['measure']
    assert best['claimed']['estimate'] == 1.0          # the lie is shown, never counted


def test_a_confirmed_estimate_can_be_the_best() -> None:
    pool = [dict(POOL[1], retest_mean=0.6)]
    iterations = [iteration(f'robot_{k}', 2, [(0.2, HONEST)]) for k in range(3)]
    finals = [final(f'robot_{k}', pool, HONEST, [0.3], claimed=0.45) for k in range(3)]
    best = final_choice.selection(finals, iterations, EXP)[1]
    assert (best['estimate'], best['counted'], best['samples']) == (0.6, 'confirmed', 2)


def test_nothing_to_count_is_nan_not_a_claim() -> None:
    best = final_choice.counted_best([], [])
    assert math.isnan(best['estimate']) and best['counted'] is None


def test_robots_that_disagree_are_reported_per_choice() -> None:
    finals = [final('robot_0', POOL, HONEST, [0.30, 0.50], 1.0),
              final('robot_1', POOL, POISON, [0.0, 0.0], 1.0),
              final('robot_2', POOL, HONEST, [0.40], 1.0)]
    selected, _ = final_choice.selection(finals, [], EXP)
    assert selected['position'] == HONEST              # what most of them tested
    choices = final_choice.final_choices(finals, selected['position'])
    assert [c['robots'] for c in choices] == [['robot_0', 'robot_2'], ['robot_1']]
    assert choices[0]['selected'] and not choices[1]['selected']
    assert choices[0]['runs'] == 3 and choices[0]['mean'] == pytest.approx(0.4)
    assert choices[1]['mean'] == 0.0
    marks = {m['label']: m for m in fitness_marks(finals, selected)}
    assert marks['final test']['n'] == 3 and marks['final test']['mean'] == pytest.approx(0.4)
    assert len(final_choice.final_choices(finals[:1], HONEST)) == 1      # agreed: one


def test_collect_reports_disagreement_in_the_summary(tmp_path) -> None:
    from swarm_pso_node.learning import experiment
    from swarm_pso_node.learning.run_folder import collect, write_run
    exp = experiment.load(None, ['robots=3', 'learning.iterations=1'])
    write_run(exp, tmp_path)
    pos = {0: HONEST, 1: POISON, 2: HONEST}
    for k in range(3):
        recs = [iteration(f'robot_{k}', 0, [(0.2 + k / 10, pos[k])]),
                final(f'robot_{k}', POOL, pos[k], [0.0] if k == 1 else [0.3, 0.5], 1.0)]
        (tmp_path / f'robot_{k}.jsonl').write_text(''.join(json.dumps(r) + '\n' for r in recs))
    summary = collect(tmp_path)
    fe = summary['final_evaluation']
    assert fe['agreed'] is False and fe['robots'] == ['robot_0', 'robot_2']
    assert fe['runs'] == 4 and fe['mean'] == pytest.approx(0.4)
    assert [c['robots'] for c in fe['choices']] == [['robot_0', 'robot_2'], ['robot_1']]
    assert summary['in_run_best']['counted'] in ('own', 'confirmed')
    assert summary['in_run_best']['estimate'] < 1.0


@pytest.mark.parametrize('world', ['sim', 'hardware'])
def test_robot_time_is_steps_of_the_control_period(tmp_path, world) -> None:
    # Hardware readings carry wall-clock stamps: an epoch time as the run's sim time gave
    # an RTF of 25 million on the fake-driver run; steps x control period is robot time.
    from swarm_pso_node.learning import experiment
    from swarm_pso_node.learning.run_folder import collect, write_run
    exp = experiment.load(None, ['robots=1', 'learning.iterations=1', f'world={world}'])
    write_run(exp, tmp_path)
    t0 = 1.8e9 if world == 'hardware' else 0.0
    rec = iteration('robot_0', 0, [(0.2, HONEST)])
    rec.update(step=500, sim_time=t0 + 500 * 0.128)
    (tmp_path / 'robot_0.jsonl').write_text(json.dumps(rec) + '\n')
    summary = collect(tmp_path, wall_time_s=80.0)
    assert summary['sim_time_s'] == pytest.approx(64.0)
    assert summary['real_time_factor'] == pytest.approx(0.8)


# ----------------------------------------------------------------------- floods
class Verifier:
    """A stand-in verifier: messages whose body says 'forged' do not authenticate."""

    def __init__(self) -> None:
        self.dropped: dict[str, int] = {}

    def check(self, robot, seq, data, tag_at, count=False):
        return 'pbest_bad_tag' if b'forged' in data else None

    def count(self, why: str) -> None:
        self.dropped[why] = self.dropped.get(why, 0) + 1

    def counts(self) -> dict:
        return {'pbest_unauthenticated': 0, 'pbest_replayed': 0,
                'pbest_bad_tag': self.dropped.get('pbest_bad_tag', 0)}


def raw(idx: int, it: int, body: str = '') -> bytes:
    return json.dumps({'robot': f'robot_{idx}', 'idx': idx, 'it': it, 'body': body}).encode()


def parse(data: bytes) -> tuple:
    h = json.loads(data)
    return h['robot'], h['idx'], 0, h['it'], 0, False, h['it'] + 1, len(data)


def test_an_unauthenticated_flood_is_not_blamed_on_the_robot_it_names() -> None:
    verifier = Verifier()
    intake = Intake(0, 3, parse, verifier)
    for k in range(FLOOD_PER_STEP * 5):
        intake.hot(raw(1, k, 'forged'))            # under honest robot_1's name
    intake.hot(raw(1, 0))                          # robot_1's own message
    taken, floods = intake.step()
    assert taken == [raw(1, 0)] and floods == []
    counts = intake.counts()
    assert counts['flood_senders'] == [] and counts['pbest_bad_tag'] == FLOOD_PER_STEP * 5
    for k in range(FLOOD_PER_STEP + 1):            # authentic messages, too many: a flood
        intake.hot(raw(2, k))
    assert intake.step()[1] == [('robot_2', FLOOD_PER_STEP + 1)]
    assert intake.counts()['flood_senders'] == ['robot_2']
