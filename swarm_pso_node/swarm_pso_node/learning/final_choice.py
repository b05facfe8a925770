"""The final choice of a run, one rule for every engine (ROS-free): which controller the
final test runs and how its runs are shared out.

Lecture W11: "best candidate solution in the final pool selected based on 5 runs of 30 s
each; performance tested over 40 runs". All robots rank the same personal bests (their
final messages) by their learning estimate (``rank_pool``), take the top
``learning.pool_size`` (0: all) and share out ``learning.pool_runs`` runs of each over the
robots other than its claimant (``pool_slots``: a claim counts only once others confirm
it). Every robot does the same number of slots, so all finish in the same step. Each
robot then shares its re-test samples (``retest_message``) and, once all are in, every
robot picks the candidate with the highest robust re-test score (``pool_choice``: the
median of the other robots' means, so neither the claimant nor one lying evaluator among
three or more decides; ties: the better learning estimate). ``pool_runs = 0`` tests the
highest estimate. The final test's ``final_runs`` runs go round-robin over the robots
(run r is robot r % N's). ``selection`` reads the choice back from the robots' records.

Used by ``RobotLearner`` (ros and inprocess engines), the batch runner and ``run_folder``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .claims import confirmed_score, confirmers
from .protocol import CandidateReport, ShareMessage
from .stats import RunningStats

Pool = list[tuple[float, int, int, CandidateReport]]    # (estimate, samples, claimant, report)


@dataclass(frozen=True)
class PoolPlan:
    """The start of the final choice: the in-run best, the candidates to re-test and every
    robot's re-test slots (pool indices, None: stand still); no slots: test ``in_run_best``."""

    in_run_best: dict[str, Any]
    pool: Pool
    slots: list[list[int | None]]


def plan_pool(messages: dict[int, ShareMessage], pool_size: int, pool_runs: int, n_robots: int,
              fallback: tuple[Any, float, int]) -> PoolPlan:
    """The final pool of these last messages (every robot's, by index), cut to ``pool_size``
    (0: all), and its re-test slots. ``fallback`` (position, estimate, samples) is the
    in-run best when nobody shared personal bests."""
    ranked = rank_pool(messages)
    if ranked:
        est, samples, _robot, rep = ranked[0]
        pos = rep.position
    else:
        pos, est, samples = fallback
    best = {'position': [float(v) for v in pos], 'estimate': float(est), 'samples': int(samples)}
    size = len(ranked) if pool_size == 0 else min(pool_size, len(ranked))
    pool = ranked[:size]
    slots = pool_slots(pool, pool_runs, n_robots) if size * pool_runs else []
    return PoolPlan(best, pool, slots)


def retest_message(robot: int, epoch: int, iterations: int, pool: Pool,
                   samples: dict[int, list[float]]) -> ShareMessage:
    """A robot's re-test results: per pool index it re-tested, its samples (a ``final``
    message of iteration ``iterations``, reports not personal bests)."""
    reports = []
    for j in sorted(samples):
        rep = pool[j][3]
        st = RunningStats()
        st.extend(samples[j])
        reports.append(CandidateReport(rep.id, np.asarray(rep.position).copy(), st, False))
    return ShareMessage(f'robot_{robot}', robot, epoch, iterations, 0, True, reports)


def chosen(pool: Pool, choice: dict[str, Any]) -> tuple[list[float], float]:
    """(position, learning estimate) of the candidate ``pool_choice`` picked."""
    est, _n, _robot, rep = pool[choice['index']]
    return [float(v) for v in rep.position], est


def final_runs_of(robot: int, runs: int, n_robots: int) -> int:
    """How many of the final test's ``runs`` runs robot ``robot`` does (run r: robot r % N)."""
    return len(range(robot, runs, n_robots))


def runs_of(samples: list[float], robot: int, n_robots: int) -> list[float]:
    """Robot ``robot``'s share of final-test samples given in run order."""
    return samples[robot::n_robots]


def rank_pool(messages: dict[int, ShareMessage]) -> list[tuple[float, int, int, CandidateReport]]:
    """The final pool: every robot's personal bests as (estimate, samples, robot, report),
    best learning estimate first.

    Every robot ranks the same messages, so all agree on the pool and its order (ties:
    the older candidate, then the lower robot index). ``robot`` is the claimant: the
    owner of the particle (validation drops personal bests claimed for another's).
    """
    ranked = []
    for i, msg in sorted(messages.items()):
        for rep in msg.reports:
            if rep.is_pbest and rep.stats.n > 0:
                ranked.append((rep.stats.mean, rep.stats.n, i, rep))
    ranked.sort(key=lambda t: (-t[0], t[3].id.born, t[2], t[3].id.particle))
    seen: set = set()
    unique = []
    for t in ranked:            # a candidate reported twice counts once (its best entry)
        if t[3].id not in seen:
            seen.add(t[3].id)
            unique.append(t)
    return unique


def pool_slots(pool: list[tuple[float, int, int, CandidateReport]], runs: int,
               n_robots: int) -> list[list[int | None]]:
    """Per robot, its re-test slots: pool indices in order, None = stand still.

    The ``runs`` of a candidate go to the robots after its claimant in ring order,
    skipping the claimant (claimant c: c + 1, c + 2, ... mod N; all to the only robot of
    a one-robot swarm): as many distinct evaluators as there can be, for the median, and
    even loads when every robot claims as many candidates (the whole pool). Every robot
    gets as many slots as the busiest one, so all end in the same step.
    """
    slots: list[list[int | None]] = [[] for _ in range(n_robots)]
    for j, (_est, _n, claimant, _rep) in enumerate(pool):
        others = [(claimant + i) % n_robots for i in range(1, n_robots)] or [claimant]
        for r in range(runs):
            slots[others[r % len(others)]].append(j)
    longest = max(len(s) for s in slots)
    return [s + [None] * (longest - len(s)) for s in slots]


def pool_choice(pool: list[tuple[float, int, int, CandidateReport]],
                results: dict[int, ShareMessage], n_robots: int) -> dict[str, Any]:
    """The pool candidate with the best robust re-test score over everyone's re-test
    results: per candidate, each evaluator's own mean (the claimant's left out unless it
    is the only robot), merged by ``claims.robust_score``. {'by': 'retest' | 'estimate',
    'index', 'pool': table}; 'estimate' when no candidate was confirmed by anyone."""
    per: dict[tuple[int, int], dict[int, RunningStats]] = {}
    for i in sorted(results):
        for rep in results[i].reports:
            by = per.setdefault((rep.id.particle, rep.id.born), {})
            by[i] = by.get(i, RunningStats()).merged(rep.stats)
    table, best, best_score = [], None, None
    for j, (est, n, sender, rep) in enumerate(pool):
        by = per.get((rep.id.particle, rep.id.born), {})
        evals = confirmers(by, sender, alone=n_robots == 1)
        score = confirmed_score(by, sender, alone=n_robots == 1)
        if score is not None and (best_score is None or score > best_score):
            best, best_score = j, score          # first in pool order on a tie
        table.append({'id': [rep.id.particle, rep.id.born], 'robot': f'robot_{sender}',
                      'position': [float(v) for v in rep.position],
                      'estimate': est, 'estimate_samples': n,
                      'retest_mean': score, 'retest_runs': sum(st.n for st in evals.values()),
                      'retest_by': [f'robot_{i}' for i in sorted(evals)]})
    return {'by': 'retest' if best is not None else 'estimate',
            'index': 0 if best is None else best, 'pool': table}


def final_record(robot: str, epoch: int, best: tuple[list[float], float],
                 choice: dict[str, Any] | None, in_run_best: dict[str, Any],
                 pool_samples: dict[int, list[float]], samples: list[float], eval_s: float,
                 step: int, sim_time: float) -> dict[str, Any]:
    """A robot's 'final' record: what was tested (``best_*``), how it was chosen
    (``selection``: by re-test of the final pool or by estimate; ``choice`` from
    ``pool_choice``), the in-run best estimate and the final test's samples."""
    retest = choice['pool'][choice['index']] if choice is not None else None
    return {'type': 'final', 'robot': robot, 'epoch': epoch,
            'best_position': best[0], 'best_fitness_estimate': best[1],
            'best_retest_mean': retest['retest_mean'] if retest else None,
            'best_retest_runs': retest['retest_runs'] if retest else 0,
            'selection': choice['by'] if choice is not None else 'estimate',
            'pool_index': choice['index'] if choice is not None else None,   # row of 'pool'
            'in_run_best': in_run_best,
            'pool': choice['pool'] if choice is not None else [],
            'pool_samples': {str(j): v for j, v in sorted(pool_samples.items())},
            'samples': samples, 'eval_s': eval_s, 'step': step, 'sim_time': sim_time}


IN_RUN_MEASURE = ('highest personal-best estimate at the end of learning (Fan et al. 2017, '
                  'Table 1 "best fitness"), counting only what can be trusted: a robot\'s own '
                  'estimates (its last iteration record) and confirmed ones (the median of '
                  'the other robots\' final-pool re-test means); claims no other robot '
                  'confirmed are left out (shown as "claimed")')


def counted_best(finals: list[dict], iterations: list[dict]) -> dict[str, Any]:
    """The in-run best over own and confirmed estimates only (``IN_RUN_MEASURE``):
    {'estimate', 'samples', 'position', 'robot', 'counted': 'own' | 'confirmed' | None,
    'counts', 'measure'}; nan with nothing to count."""
    best: dict[str, Any] = {'estimate': float('nan'), 'samples': 0, 'position': None,
                            'robot': None, 'counted': None}
    cands = []
    last: dict[str, dict] = {}
    for r in iterations:             # each robot's latest record (a restart's wins)
        key = (int(r.get('iteration', -1)), int(r.get('epoch', 0)))
        robot = str(r.get('robot'))
        if robot not in last or key >= (int(last[robot].get('iteration', -1)),
                                        int(last[robot].get('epoch', 0))):
            last[robot] = r
    for robot, r in sorted(last.items()):
        own = [(float(p['pbest_mean']), int(p.get('pbest_n', 0)), p.get('pbest_position'))
               for p in r.get('particles', []) if p.get('pbest_mean') is not None]
        if not own and r.get('best_estimate') is not None:
            own = [(float(r['best_estimate']), int(r.get('best_samples', 0)),
                    r.get('best_position'))]
        cands += [(est, n, pos, robot, 'own') for est, n, pos in own if math.isfinite(est)]
    seen = set()
    for f in sorted(finals, key=lambda f: str(f['robot'])):
        for row in f.get('pool') or []:
            key = (row.get('robot'), tuple(row.get('id') or ()))
            if row.get('retest_mean') is None or key in seen:
                continue
            seen.add(key)
            cands.append((float(row['retest_mean']), int(row.get('retest_runs', 0)),
                          row.get('position'), row.get('robot'), 'confirmed'))
    if cands:
        est, n, pos, robot, how = max(cands, key=lambda c: c[0])      # first on a tie
        best.update(estimate=est, samples=n, position=pos, robot=robot, counted=how)
    return {'measure': IN_RUN_MEASURE, 'counts': 'own and confirmed estimates', **best}


def final_choices(finals: list[dict], selected_position: Any) -> list[dict[str, Any]]:
    """The final test per controller the robots tested (one entry when they agree):
    {'position', 'robots', 'runs', 'mean', 'std', 'selected'}, the selected one first.
    Samples of robots that tested different controllers are never averaged together."""
    groups: dict[tuple, list[dict]] = {}
    for f in sorted(finals, key=lambda r: str(r['robot'])):
        groups.setdefault(tuple(f['best_position']), []).append(f)
    out = []
    for pos, fs in groups.items():
        xs = [float(s) for f in fs for s in f.get('samples', [])]
        out.append({'position': list(pos), 'robots': [str(f['robot']) for f in fs],
                    'runs': len(xs), 'mean': float(np.mean(xs)) if xs else None,
                    'std': float(np.std(xs, ddof=1)) if len(xs) > 1 else None,
                    'selected': selected_position is not None
                    and list(pos) == list(selected_position)})
    out.sort(key=lambda c: not c['selected'])
    return out


def selection(finals: list[dict], iterations: list[dict], exp: dict[str, Any]
               ) -> tuple[dict[str, Any], dict[str, Any]]:
    """What the final test tested (``selected``) and the in-run best estimate
    (``counted_best``: own and confirmed estimates only; the highest claim, confirmed or
    not, as ``claimed``).

    The robots agree on the choice; should they not (faults), the choice most of them
    tested counts (ties: the lowest robot).
    """
    learn = exp['learning']
    in_run = counted_best(finals, iterations)
    claimed = {'estimate': float('nan'), 'samples': 0, 'position': None}
    selected = {'by': 'estimate', 'pool_size': learn.get('pool_size', 0),
                'runs_per_candidate': learn.get('pool_runs', 0), 'eval_s': learn['final_eval_s'],
                'estimate': float('nan'), 'retest_mean': None, 'retest_runs': 0,
                'position': None}
    if finals:
        votes: dict[tuple, list[dict]] = {}
        for f in sorted(finals, key=lambda r: r['robot']):
            votes.setdefault(tuple(f['best_position']), []).append(f)
        f = max(votes.values(), key=len)[0]
        selected.update(by=f.get('selection', 'estimate'), estimate=f['best_fitness_estimate'],
                        retest_mean=f.get('best_retest_mean'), retest_runs=f.get('best_retest_runs', 0),
                        position=f['best_position'], pool_size=len(f.get('pool', [])))
        if f.get('in_run_best'):
            claimed.update({k: f['in_run_best'][k] for k in ('estimate', 'samples', 'position')})
        else:
            claimed.update(estimate=f['best_fitness_estimate'], position=f['best_position'])
    elif iterations:
        selected.update(estimate=in_run['estimate'], position=in_run['position'])
    in_run['claimed'] = claimed      # the swarm's highest claim (the pool's top), not counted
    return selected, in_run
