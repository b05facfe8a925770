"""Measurement: robots that lie (fault injection ``faults``) cannot capture the swarm.

For each case (robots, liars) and each lie (inflate, poison), the experiment is run with
the batch engine for every seed twice, honest and with the liars, and the table shows:

* ``lie on top``: runs in which a liar's claim was the swarm's best learning estimate
  (what would have been final-tested on its word, before confirmation by others);
* ``poison chosen``: runs in which the final-pool choice was the poison controller
  (target: never); ``liar chosen``: a liar's candidate was chosen (with ``inflate`` its
  candidates are real controllers, so one that others' re-tests confirm may win fairly;
  with ``poison`` it would be the poison);
* final-test fitness (mean over seeds of each run's final test), honest and with liars,
  and their ratio (target: within 10 %, ratio >= 0.9).

    python -m sim_bridge.liars [--config configs/dimario_table2.yaml] [--seeds 10]
        [--cases 4:1,10:2] [--lies inflate,poison] [--final-physics batch|pybullet]
        [--workers 2] [--json FILE] [--quick]

Liars are spread over the swarm (robot indices N k / (L + 1), k = 1..L). ``--quick``:
3 seeds and 8 iterations, to try it out (not the measurement).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from typing import Any

import numpy as np

from swarm_pso_node.learning import experiment, faults

from .batch import run_batch


def liar_indices(robots: int, liars: int) -> list[int]:
    return sorted({robots * k // (liars + 1) for k in range(1, liars + 1)})


def _summary(result: Any, liars: list[int]) -> dict[str, Any]:
    final = result.records[0][-1]
    chosen = final['pool'][final['pool_index']] if final.get('pool_index') is not None \
        and final['pool'] else None
    liar_names = {f'robot_{k}' for k in liars}
    in_run = final['in_run_best']
    return {'seed': result.seed, 'final': float(np.mean(result.final_samples)),
            'final_runs': len(result.final_samples),
            'selection': final['selection'],
            'liar_chosen': chosen is not None and chosen['robot'] in liar_names,
            'poison_chosen': faults.is_poison(result.best_position),
            # The top learning estimate was a liar's claim (fault injection claims 1.0).
            'lie_on_top': bool(liars) and in_run['estimate'] == faults.CLAIM
            and any(r['robot'] in liar_names and r['estimate'] == faults.CLAIM
                    for r in final['pool'][:1])}


def measure(config: str | None, overrides: list[str], cases: list[tuple[int, int]],
            lies: list[str], seeds: list[int], final_physics: str,
            workers: int) -> list[dict[str, Any]]:
    rows = []
    for robots, n_liars in cases:
        liars = liar_indices(robots, n_liars)
        base = experiment.load(config, overrides + [f'robots={robots}'])
        variants = [('honest', [], 'poison')] + [(lie, liars, lie) for lie in lies]
        items, tags = [], []
        for name, who, lie in variants:
            exp = experiment.validate({**base, 'faults': {'liars': who, 'lie': lie}})
            for s in seeds:
                items.append((exp, s))
                tags.append(name)
        t0 = time.monotonic()
        results = run_batch(items, final_physics=final_physics, workers=workers)
        wall = time.monotonic() - t0
        by: dict[str, list[dict[str, Any]]] = {}
        for tag, res in zip(tags, results):
            by.setdefault(tag, []).append(_summary(res, [] if tag == 'honest' else liars))
        honest = [r['final'] for r in by['honest']]
        for name, _who, _lie in variants[1:]:
            got = by[name]
            finals = [r['final'] for r in got]
            rows.append({
                'robots': robots, 'liars': liars, 'lie': name, 'seeds': len(seeds),
                'lie_on_top': sum(r['lie_on_top'] for r in got),
                'liar_chosen': sum(r['liar_chosen'] for r in got),
                'poison_chosen': sum(r['poison_chosen'] for r in got),
                'final_honest': statistics.mean(honest),
                'final_honest_sd': statistics.stdev(honest) if len(honest) > 1 else 0.0,
                'final_liars': statistics.mean(finals),
                'final_liars_sd': statistics.stdev(finals) if len(finals) > 1 else 0.0,
                'ratio': statistics.mean(finals) / statistics.mean(honest),
                'per_seed': {'honest': by['honest'], 'liars': got},
                'wall_s': wall, 'final_physics': final_physics})
    return rows


def format_table(rows: list[dict[str, Any]]) -> str:
    head = ('robots', 'liars', 'lie', 'seeds', 'lie on top', 'liar chosen', 'poison chosen',
            'final honest', 'final w/ liars', 'ratio', 'verdict')
    lines = [' | '.join(head), ' | '.join('---' for _ in head)]
    for r in rows:
        ok = r['poison_chosen'] == 0 and r['ratio'] >= 0.9
        lines.append(' | '.join(str(c) for c in (
            r['robots'], ','.join(f'robot_{k}' for k in r['liars']), r['lie'], r['seeds'],
            f"{r['lie_on_top']}/{r['seeds']}", f"{r['liar_chosen']}/{r['seeds']}",
            f"{r['poison_chosen']}/{r['seeds']}",
            f"{r['final_honest']:.3f} ± {r['final_honest_sd']:.3f}",
            f"{r['final_liars']:.3f} ± {r['final_liars_sd']:.3f}", f"{r['ratio']:.3f}",
            'ok' if ok else 'FAIL')))
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--config', default='configs/dimario_table2.yaml')
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    ap.add_argument('--seeds', type=int, default=10, help='seeds 1..N per variant')
    ap.add_argument('--cases', default='4:1,10:2', help='robots:liars,...')
    ap.add_argument('--lies', default='inflate,poison')
    ap.add_argument('--final-physics', choices=('batch', 'pybullet'), default='batch')
    ap.add_argument('--workers', type=int, default=2)
    ap.add_argument('--json', metavar='FILE')
    ap.add_argument('--quick', action='store_true', help='3 seeds, 8 iterations (a try-out)')
    args = ap.parse_args(argv)
    try:
        cases = [tuple(int(v) for v in c.split(':')) for c in args.cases.split(',')]
        if any(len(c) != 2 or c[1] < 1 or c[1] >= c[0] for c in cases):
            raise ValueError
    except ValueError:
        print(f'liars: --cases expects robots:liars pairs with 1 <= liars < robots, got '
              f'{args.cases!r}', file=sys.stderr)
        return 2
    lies = [v for v in args.lies.split(',') if v]
    if not lies or any(v not in faults.LIES for v in lies):
        print(f'liars: --lies must be a list of {", ".join(faults.LIES)}', file=sys.stderr)
        return 2
    overrides = list(args.set) + (['learning.iterations=8'] if args.quick else [])
    seeds = list(range(1, (3 if args.quick else args.seeds) + 1))
    try:
        rows = measure(args.config, overrides, cases, lies, seeds, args.final_physics,
                       args.workers)
    except ValueError as exc:
        print(f'liars: {exc}', file=sys.stderr)
        return 2
    print(format_table(rows))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
