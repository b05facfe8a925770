"""Reproduce a paper's experiment: its sweep, its report, and its claims checked on the data.

    scripts/reproduce NAME [--quick] [--out DIR] [--engine E] [--workers N] [--ray [ADDR]]
                      [--resume] [--seeds N]

NAME is a spec in experiments/ (experiments/NAME.yaml): a sweep spec (see
scripts/sweep) plus ``claims``, each a published number or qualitative finding with
the selection of runs it is about. The verdicts are computed from the runs, never
typed in:

* ``compare``: configuration ``a`` vs ``b`` with Welch's t-test (two-sided, alpha 0.05
  unless given): ``expect: greater`` / ``less`` holds when the difference has that sign
  and p < alpha; ``expect: equal`` holds when p >= alpha; ``not_greater`` /
  ``not_less`` (e.g. "does not help") hold unless a is significantly greater / less;
* ``value``: a published mean (``published``); reproduced when it lies in the 95 % CI
  of ours;
* ``bound``: one configuration's mean against a number (``than``) with a one-sample
  t-test: ``expect: greater`` / ``less`` holds when significant in that direction
  (e.g. "the diversity increases": normalised diversity greater than 1);
* ``ranking``: configurations listed best first (``order``); "same ranking" when our
  means are in that order;
* ``fan_ranking``: Fan et al. 2017's t-test table cell: three configurations ranked best
  first (``order``) with the published symbols (rank 1 vs 2, 1 vs 3, 2 vs 3) by their
  rule on the t-test p-value: ">>" p < 0.05, ">" 0.05 <= p <= 0.90, "=" p > 0.90; ours
  ranks by mean and assigns the symbols from Welch's t-test: "reproduced" when ranking
  and symbols agree, "same ranking" when only the order does.

A selection is a mapping of configuration values (e.g. ``{variant: nr, robots: 4}``).
Claims compare the spec's ``metric`` unless they name their own (``metric:``).
The table "published | ours | verdict" is appended to DIR/report.md and written to
DIR/claims.json.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from swarm_pso_node.learning.results import atomic_write_text
from . import report as report_tool
from . import sweep as sweep_tool

EXPERIMENTS = sweep_tool.ROOT / 'experiments'


def select(results: list[dict[str, Any]], where: dict[str, Any], metric: str) -> np.ndarray:
    values = [r['metrics'][metric] for r in results if r.get('status') == 'ok'
              and all(r['config'].get(k) == v for k, v in where.items())
              and r['metrics'].get(metric) is not None]
    return np.asarray(values, dtype=float)


def _ours(x: np.ndarray) -> str:
    d = report_tool.describe(x)
    return f"{d['mean']:.3f} [{d['ci_low']:.3f}, {d['ci_high']:.3f}] (n={d['n']})"


def _name(where: dict[str, Any]) -> str:
    return ', '.join(f'{k}={v}' for k, v in where.items())


def _short(selections: list[dict[str, Any]]) -> list[str]:
    """Names of selections by what tells them apart (e.g. just the algorithm)."""
    keys = [k for k in selections[0] if len({str(w.get(k)) for w in selections}) > 1]
    return [', '.join(str(w[k]) for k in keys) or _name(w) for w in selections]


EXPECT = {'greater': '>', 'less': '<', 'equal': '=', 'not_greater': '<=', 'not_less': '>='}


def evaluate(claim: dict[str, Any], results: list[dict[str, Any]],
             metric: str = 'final_mean') -> dict[str, Any]:
    """One claim's row: what was published, what we measured, and the verdict."""
    kind = claim.get('kind')
    metric = claim.get('metric', metric)
    alpha = float(claim.get('alpha', 0.05))
    row = {'id': claim.get('id', ''), 'claim': claim.get('text', ''), 'kind': kind}
    if kind == 'compare':
        a, b = select(results, claim['a'], metric), select(results, claim['b'], metric)
        if a.size < 2 or b.size < 2:
            return {**row, 'ours': 'too few runs', 'verdict': 'not evaluated'}
        test = stats.ttest_ind(a, b, equal_var=False)
        diff = a.mean() - b.mean()
        expect = claim['expect']
        if expect not in EXPECT:
            raise ValueError(f"claim {row['id']!r}: expect must be one of {', '.join(EXPECT)}")
        significant = test.pvalue < alpha
        held = {'equal': not significant,
                'greater': significant and diff > 0, 'less': significant and diff < 0,
                'not_greater': not (significant and diff > 0),
                'not_less': not (significant and diff < 0)}[expect]
        sign = EXPECT[expect]
        name_a, name_b = _short([claim['a'], claim['b']])
        row.update(published=f'{name_a} {sign} {name_b}',
                   ours=f"{_ours(a)} vs {_ours(b)}; Welch p = {test.pvalue:.3g}",
                   verdict='reproduced' if held else 'not reproduced', p=float(test.pvalue),
                   diff=float(diff))
    elif kind == 'value':
        x = select(results, claim['select'], metric)
        if x.size < 2:
            return {**row, 'ours': 'too few runs', 'verdict': 'not evaluated'}
        d = report_tool.describe(x)
        published = float(claim['published'])
        row.update(published=f"{published:g} ({_name(claim['select'])})", ours=_ours(x),
                   verdict=('reproduced within CI' if d['ci_low'] <= published <= d['ci_high']
                            else 'not reproduced'), mean=d['mean'])
    elif kind == 'bound':
        x = select(results, claim['select'], metric)
        if x.size < 2:
            return {**row, 'ours': 'too few runs', 'verdict': 'not evaluated'}
        than, expect = float(claim['than']), claim['expect']
        if expect not in ('greater', 'less'):
            raise ValueError(f"claim {row['id']!r}: a bound expects greater or less")
        test = stats.ttest_1samp(x, than, alternative=expect)
        row.update(published=f"{_name(claim['select'])}: {metric} {EXPECT[expect]} {than:g}",
                   ours=f'{_ours(x)}; one-sided p = {test.pvalue:.3g}',
                   verdict='reproduced' if test.pvalue < alpha else 'not reproduced',
                   p=float(test.pvalue))
    elif kind == 'ranking':
        data = [select(results, where, metric) for where in claim['order']]
        if any(x.size < 2 for x in data):
            return {**row, 'ours': 'too few runs', 'verdict': 'not evaluated'}
        means = [float(x.mean()) for x in data]
        same = all(m1 > m2 for m1, m2 in zip(means, means[1:]))
        names = _short(claim['order'])
        row.update(published=' > '.join(names),
                   ours=', '.join(f'{n} {m:.3f}' for n, m in zip(names, means)),
                   verdict='same ranking' if same else 'not reproduced')
    elif kind == 'fan_ranking':
        data = [(i, select(results, where, metric)) for i, where in enumerate(claim['order'])]
        if any(x.size < 2 for _, x in data):
            return {**row, 'ours': 'too few runs', 'verdict': 'not evaluated'}
        ours = sorted(data, key=lambda t: -t[1].mean())
        symbols = [fan_symbol(stats.ttest_ind(ours[a][1], ours[b][1], equal_var=False).pvalue)
                   for a, b in ((0, 1), (0, 2), (1, 2))]
        names = _short(claim['order'])
        fmt = lambda order, sym: (f'#1 {order[0]} ({sym[0]}, {sym[1]}), #2 {order[1]} '  # noqa: E731
                                  f'({sym[2]}), #3 {order[2]}')
        same_order = [i for i, _ in ours] == [0, 1, 2]
        row.update(published=fmt(names, claim['symbols']),
                   ours=fmt([names[i] for i, _ in ours], symbols) + ' (means '
                   + ', '.join(f'{x.mean():.3f}' for _, x in ours) + ')',
                   verdict=('reproduced' if same_order and symbols == list(claim['symbols'])
                            else 'same ranking' if same_order else 'not reproduced'))
    else:
        raise ValueError(f"claim {row['id']!r}: unknown kind {kind!r} "
                         '(compare, value, bound, ranking, fan_ranking)')
    return row


def fan_symbol(p: float) -> str:
    """Fan et al. 2017's rule: ">>" p < 0.05, ">" 0.05 <= p <= 0.90, "=" p > 0.90."""
    return '>>' if p < 0.05 else '>' if p <= 0.90 else '='


def claims_table(rows: list[dict[str, Any]]) -> str:
    lines = ['## Published vs ours', '', '| claim | published | ours (mean [95 % CI]) | verdict |',
             '|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['id']}: {r['claim']} | {r.get('published', '')} | {r.get('ours', '')} | "
                     f"**{r['verdict']}** |")
    counts = {}
    for r in rows:
        counts[r['verdict']] = counts.get(r['verdict'], 0) + 1
    lines += ['', 'Verdicts: ' + ', '.join(f'{v} {n}' for v, n in counts.items()), '']
    return '\n'.join(lines)


def reproduce(name: str, out: Path, *, quick: bool, engine: str | None, workers: int,
              use_ray: bool, ray_address: str | None, resume: bool, seeds: int | None,
              command: str, progress: bool = True, report_only: bool = False
              ) -> list[dict[str, Any]]:
    path = EXPERIMENTS / f'{name}.yaml'
    if not path.is_file():
        known = sorted(p.stem for p in EXPERIMENTS.glob('*.yaml'))
        raise sweep_tool.SpecError(f'no reproduction {name!r} (known: {", ".join(known)})')
    spec = sweep_tool.load_spec(path, seeds=seeds, quick=quick, engine=engine)
    if report_only:                 # the claims and the report again, from the runs as they are
        meta, _ = report_tool.load_results(out)
        spec = {**meta['spec'], 'claims': spec['claims'], 'lines': spec.get('lines')}
        atomic_write_text(out / 'sweep.json', json.dumps({**meta, 'spec': spec}, indent=2))
        command = meta.get('command', command)
    else:
        sweep_tool.sweep(spec, out, workers=workers, use_ray=use_ray, ray_address=ray_address,
                         resume=resume, progress=progress, log=lambda m: print(m, file=sys.stderr),
                         command=command)
    report_tool.report(out, title=f"{spec['name']}: {spec.get('paper', '')}".strip(': '))
    meta, results = report_tool.load_results(out)
    wall = float(meta.get('wall_time_s', float('nan')))
    rows = [evaluate(c, results, spec['metric']) for c in spec['claims']]
    atomic_write_text(out / 'claims.json', json.dumps(rows, indent=2))
    text = (out / 'report.md').read_text()
    workers = meta.get('workers', workers)
    quick = meta['spec'].get('quick', quick)
    header = (f"Command: `{command}`; sweep wall time {wall / 60:.1f} min on "
              f"{workers} worker(s){' (quick settings)' if quick else ''}.\n\n")
    title, _, rest = text.partition('\n')
    atomic_write_text(out / 'report.md', f'{title}\n\n{header}{claims_table(rows)}{rest}')
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/reproduce', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('name', help='a spec in experiments/ (without .yaml)')
    ap.add_argument('--out', help='sweep folder (default runs/reproduce-NAME[-quick])')
    ap.add_argument('--quick', action='store_true', help="the spec's quick (smoke) settings")
    ap.add_argument('--engine', choices=sweep_tool.ENGINES)
    ap.add_argument('--workers', type=int, default=os.cpu_count() or 1)
    ap.add_argument('--ray', nargs='?', const='', default=None, metavar='ADDRESS')
    ap.add_argument('--resume', action='store_true')
    ap.add_argument('--seeds', type=int)
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--report-only', action='store_true',
                    help='run nothing: the report and the claims again from the runs in --out '
                         "(e.g. after editing the spec's claims)")
    args = ap.parse_args(argv)
    out = Path(args.out or sweep_tool.ROOT / 'runs' / f"reproduce-{args.name}{'-quick' if args.quick else ''}")
    use_ray = args.ray is not None
    address = (args.ray or os.environ.get('RAY_ADDRESS') or None) if use_ray else None
    command = 'scripts/reproduce ' + ' '.join(argv if argv is not None else sys.argv[1:])
    try:
        rows = reproduce(args.name, out, quick=args.quick, engine=args.engine,
                         workers=args.workers, use_ray=use_ray, ray_address=address,
                         resume=args.resume, seeds=args.seeds, command=command,
                         progress=not args.no_progress, report_only=args.report_only)
    except (sweep_tool.SpecError, ValueError) as exc:
        print(f'reproduce: {exc}', file=sys.stderr)
        return 2
    for r in rows:
        print(f"{r['id']:<6} {r['verdict']:<22} {r.get('ours', '')}")
    print(f'report: {out / "report.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
