"""Limited-time planner (Di Mario & Martinoli 2014, Eqs. 3, 4, 6, 7; Tables I and II)."""
from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import pytest

from swarm_pso_node.learning.planner import plan, total_evaluation_time, wall_clock_time
from swarm_bringup.plan import main, parse_duration

REPO = Path(__file__).resolve().parents[2]
KEYS = {'population', 'iterations', 'eval_s', 'reevaluations', 'particles_per_robot',
        'wall_clock_s', 'total_eval_s', 'min_eval_s', 'warnings'}


def test_table_2_limited_time():
    r = plan(7200, robots=4, dim=24, eval_s=20, reevaluations=1)
    assert r['population'] == 24 and r['iterations'] == 30      # Table II
    assert r['particles_per_robot'] == 6
    assert r['wall_clock_s'] == pytest.approx(7200.0)           # Eq. 4 fills the 2 h exactly
    assert r['total_eval_s'] == pytest.approx(20 * 24 * 30 * 2)  # Eq. 3
    assert r['warnings'] == []
    assert KEYS <= set(r)


def test_table_1_full_time_is_417_hours():
    r = plan(10 ** 9, robots=1, dim=24, eval_s=150, reevaluations=1, population=100, iterations=50)
    assert r['total_eval_s'] / 3600 == pytest.approx(416.7, abs=0.1)   # "approximately 417 h"
    assert r['wall_clock_s'] == r['total_eval_s']                      # one robot
    # Limited-time vs full-time: "reduced more than 52 times" (Sec. 4.7).
    limited = plan(7200, robots=4, dim=24, eval_s=20, reevaluations=1)
    assert r['total_eval_s'] / limited['total_eval_s'] > 52


@pytest.mark.parametrize('robots,dim,t_e,n_re,budget', [
    (1, 24, 20, 1, 7200), (3, 24, 15, 0, 3600), (8, 24, 20, 1, 7200), (30, 24, 10, 2, 5000),
    (5, 22, 60, 1, 36000), (7, 3, 7.5, 1, 999),
])
def test_property_eqs_4_6_7(robots, dim, t_e, n_re, budget):
    r = plan(budget, robots=robots, dim=dim, eval_s=t_e, reevaluations=n_re)
    assert r['population'] == max(dim, robots)                              # Eq. 6
    ppr = math.ceil(r['population'] / robots)
    assert r['particles_per_robot'] == ppr
    n_i = r['iterations']
    assert n_i == math.floor(budget / (t_e * ppr * (n_re + 1)))            # Eq. 7
    assert wall_clock_time(t_e, r['population'], robots, n_i, n_re) <= budget
    assert wall_clock_time(t_e, r['population'], robots, n_i + 1, n_re) > budget   # maximal
    assert r['wall_clock_s'] == pytest.approx(t_e * ppr * n_i * (n_re + 1))
    t_tot = total_evaluation_time(t_e, r['population'], n_i, n_re)
    assert r['total_eval_s'] == pytest.approx(t_tot)


def test_more_robots_means_more_iterations():
    its = [plan(7200, robots=n, dim=24, eval_s=20, reevaluations=1)['iterations']
           for n in (1, 2, 4, 8)]
    assert its == [7, 15, 30, 60]


def test_evaluation_span_guideline():
    # Sec. 4.3: 0.25 m/s across a 4 m arena takes 16 s.
    r = plan(7200, robots=1, dim=24, eval_s=10, reevaluations=1, arena_side=4.0)
    assert r['min_eval_s'] == pytest.approx(16.0)
    assert any('below 16 s' in w for w in r['warnings'])
    assert not plan(7200, robots=1, dim=24, eval_s=20, reevaluations=1, arena_side=4.0)['warnings']


def test_pose_randomisation_flag():
    r = plan(7200, robots=4, dim=24, eval_s=20, reevaluations=1, randomise_s=3.0)
    assert r['iterations'] == math.floor(7200 / (23 * 6 * 2))
    assert r['per_evaluation_s'] == 23.0 and r['eval_s'] == 20.0


def test_uneven_population_and_over_budget_warnings():
    r = plan(7200, robots=5, dim=24, eval_s=20, reevaluations=1)
    assert r['particles_per_robot'] == 5 and r['particles_total'] == 25
    assert any('evenly' in w for w in r['warnings'])
    r = plan(7200, robots=4, dim=24, eval_s=20, reevaluations=1, iterations=40)
    assert r['iterations'] == 40 and any('more than the budget' in w for w in r['warnings'])
    r = plan(7200, robots=4, dim=24, eval_s=20, reevaluations=1, population=10)
    assert any('Eq. 6' in w for w in r['warnings'])


@pytest.mark.parametrize('kwargs', [
    dict(budget_s=0), dict(budget_s=-5), dict(robots=0), dict(dim=0), dict(eval_s=0),
    dict(reevaluations=-1), dict(budget_s=100), dict(population=0), dict(iterations=0),
    dict(max_speed=0), dict(robots=2.5), dict(budget_s=float('nan')),
])
def test_invalid_inputs(kwargs):
    args = dict(budget_s=7200, robots=4, dim=24, eval_s=20, reevaluations=1) | kwargs
    with pytest.raises(ValueError):
        plan(**args)


@pytest.mark.parametrize('text,seconds', [
    ('7200', 7200), ('120m', 7200), ('2h', 7200), ('1h30m', 5400), ('20s', 20), ('1.5h', 5400),
    (' 2H ', 7200), ('1h 30m 15s', 5415),
])
def test_parse_duration(text, seconds):
    assert parse_duration(text) == pytest.approx(seconds)


@pytest.mark.parametrize('text', ['', '2x', 'h', '2h3', 'abc', '-5', '2 hours', '1h-30m'])
def test_parse_duration_rejects(text):
    with pytest.raises(ValueError):
        parse_duration(text)


def test_cli_in_process_json(capsys):
    assert main(['--budget', '2h', '--robots', '4', '--dim', '24', '--eval', '20',
                 '--reevaluations', '1', '--json']) == 0
    r = json.loads(capsys.readouterr().out)
    assert KEYS <= set(r) and r['population'] == 24 and r['iterations'] == 30


def test_cli_in_process_table_and_errors(capsys):
    assert main(['--budget', '7200', '--robots', '4', '--dim', '24', '--eval', '20']) == 0
    out = capsys.readouterr().out
    assert 'iterations N_i' in out and '30' in out
    for bad in (['--budget', '2x', '--robots', '4', '--dim', '24', '--eval', '20'],
                ['--budget', '10s', '--robots', '4', '--dim', '24', '--eval', '20'],
                ['--budget', '2h', '--robots', '0', '--dim', '24', '--eval', '20']):
        with pytest.raises(SystemExit) as exc:
            main(bad)
        assert exc.value.code == 2
        assert 'error' in capsys.readouterr().err


def test_scripts_plan_wrapper():
    # One real subprocess through the bash wrapper: JSON, then a bad duration.
    script = REPO / 'scripts' / 'plan'
    env = dict(os.environ)
    common = ['--robots', '4', '--dim', '24', '--eval', '20']
    ok = subprocess.run([str(script), '--budget', '2h', *common, '--reevaluations', '1', '--json'],
                        capture_output=True, text=True, env=env, timeout=60)
    assert ok.returncode == 0, ok.stderr
    r = json.loads(ok.stdout)
    assert KEYS <= set(r) and r['iterations'] == 30
    bad = subprocess.run([str(script), '--budget', 'two hours', *common],
                         capture_output=True, text=True, env=env, timeout=60)
    assert bad.returncode == 2 and 'invalid duration' in bad.stderr
