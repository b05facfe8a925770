"""Reproduce a paper's experiment: its sweep, its report, and its claims checked on the data.

    scripts/reproduce NAME [--quick] [--out DIR] [--engine E] [--workers N] [--ray [ADDR]]
                      [--resume] [--seeds N]

NAME is a spec in experiments/ (experiments/NAME.yaml): a sweep spec (see
scripts/sweep) plus ``claims``, each a published number or qualitative finding with
the selection of runs it is about, its ``source`` (section, table or figure) and the
sentence it tests (``quote``). The verdicts are computed from the runs, never typed in
(rules: swarm_bringup/verdicts.py): reproduced, contradicted or inconclusive, by the
paper's test (``test``), Holm-corrected over the paper's claims.

* ``compare``: configuration ``a`` vs ``b``; ``expect: greater`` / ``less`` (a
  significant difference), ``equal`` (TOST within ``margin``), ``not_less`` /
  ``not_greater`` (non-inferiority within ``margin``);
* ``value``: a published mean (``published``) equivalent to ours within ``margin``;
* ``bound``: one configuration's mean against a number (``than``), ``expect: greater``
  / ``less`` (e.g. "the diversity increases": normalised diversity greater than 1);
* ``ranking``: configurations listed best first (``order``), every adjacent pair
  significant;
* ``fan_ranking``: Fan et al. 2017's t-test table cell: three configurations ranked best
  first (``order``) with the published symbols (rank 1 vs 2, 1 vs 3, 2 vs 3) by their
  rule on the t-test p-value: ">>" p < 0.05, ">" 0.05 <= p <= 0.90, "=" p > 0.90; a ">>"
  pair must be significant, a ">" / "=" pair equivalent within ``margin``;
* ``spread``: the standard deviation of ``a`` vs ``b`` (Brown-Forsythe), ``expect:
  greater`` / ``less`` (e.g. "GWO is more stable");
* ``drop``: a published relative drop 1 - mean(a) / mean(b) (``published``, e.g. 0.24)
  equivalent to ours within ``margin``.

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

from swarm_pso_node.learning.results import atomic_write_text
from . import report as report_tool
from . import verdicts
from . import sweep as sweep_tool

EXPERIMENTS = sweep_tool.ROOT / 'experiments'


def select(results: list[dict[str, Any]], where: dict[str, Any], metric: str) -> np.ndarray:
    values = [r['metrics'][metric] for r in results if r.get('status') == 'ok'
              and all(r['config'].get(k) == v for k, v in where.items())
              and r['metrics'].get(metric) is not None]
    return np.asarray(values, dtype=float)


def evaluate_all(claims: list[dict[str, Any]], results: list[dict[str, Any]],
                 metric: str = 'final_mean', quick: bool = False) -> list[dict[str, Any]]:
    """Every claim's row (published, ours, verdict), Holm-corrected over these claims."""
    rows = [verdicts.measure(c, lambda where, m: select(results, where, m), metric)
            for c in claims]
    return verdicts.decide(rows, quick=quick)


def evaluate(claim: dict[str, Any], results: list[dict[str, Any]],
             metric: str = 'final_mean') -> dict[str, Any]:
    """One claim's row on its own (a family of one: no correction)."""
    return evaluate_all([claim], results, metric)[0]


def claims_table(rows: list[dict[str, Any]], quick: bool = False) -> str:
    lines = ['## Published vs ours', '']
    if quick:
        lines += ['Quick (smoke) settings: no verdict below is conclusive; `would_be` in '
                  'claims.json says what these numbers would give.', '']
    lines += ['Verdicts: reproduced / contradicted / inconclusive, Holm-corrected over the '
              "claims below, each by its paper's test; a no-difference claim only by an "
              'equivalence test within its margin (docs/reproduction/README.md).', '',
              '| claim | source: quoted | published | ours (mean [95 % CI]) | verdict |',
              '|---|---|---|---|---|']
    for r in rows:
        source = r.get('source', '')
        quote = r.get('quote', '')
        cited = f'{source}: "{quote}"' if quote else source
        shown = r['verdict'] if 'would_be' not in r else f"{r['verdict']}; would be {r['would_be']}"
        lines.append(f"| {r['id']}: {r['claim']} | {cited} | {r.get('published', '')} | "
                     f"{r.get('ours', '')} | **{shown}** |")
    lines += ['', 'Verdicts: ' + ', '.join(f'{v} {n}' for v, n in verdicts.counts(rows).items()), '']
    return '\n'.join(lines)


def spec_path(name: str) -> Path:
    path = EXPERIMENTS / f'{name}.yaml'
    if not path.is_file():
        known = sorted(p.stem for p in EXPERIMENTS.glob('*.yaml'))
        raise sweep_tool.SpecError(f'no reproduction {name!r} (known: {", ".join(known)})')
    return path


def judge(out: Path, claims: list[dict[str, Any]], metric: str, *, command: str | None = None,
          title: str | None = None, report_metric: str | None = None,
          loaded: tuple | None = None) -> list[dict[str, Any]]:
    """The report of ``out`` with the verdicts of ``claims`` on its runs: everything is
    computed (and a missing input is an error) before anything is written."""
    loaded = loaded or report_tool.load_results(out)
    meta, results, _source = loaded
    quick = bool(meta['spec'].get('quick'))
    rows = evaluate_all(claims, results, metric, quick=quick)
    spec = meta['spec']
    report_tool.report(out, report_metric, title or title_of(spec), loaded=loaded)
    atomic_write_text(out / 'claims.json', json.dumps(rows, indent=2))
    text = (out / 'report.md').read_text()
    wall = float(meta.get('wall_time_s', float('nan')))
    header = (f"Command: `{command or meta.get('command', '')}`; sweep wall time "
              f"{wall / 60:.1f} min on {meta.get('workers', '?')} worker(s)"
              f"{' (quick settings)' if quick else ''}.\n\n")
    head, _, rest = text.partition('\n')
    atomic_write_text(out / 'report.md', f'{head}\n\n{header}{claims_table(rows, quick)}{rest}')
    return rows


def title_of(spec: dict[str, Any]) -> str:
    return f"{spec['name']}: {spec.get('paper', '')}".strip(': ')


def current_claims(meta: dict[str, Any]) -> tuple[list[dict[str, Any]], str, str]:
    """(claims, metric, title) of a reproduction folder: its spec's in experiments/ as they
    are now (the claim definitions are judged afresh), else those it was run with."""
    spec = meta['spec']
    path = EXPERIMENTS / f"{spec.get('name', '')}.yaml"
    if path.is_file():
        spec = sweep_tool.load_spec(path)
    return spec.get('claims') or [], spec.get('metric', 'final_mean'), title_of(spec)


def reproduce(name: str, out: Path, *, quick: bool, engine: str | None, workers: int,
              use_ray: bool, ray_address: str | None, resume: bool, seeds: int | None,
              command: str, progress: bool = True, report_only: bool = False
              ) -> list[dict[str, Any]]:
    spec = sweep_tool.load_spec(spec_path(name), seeds=seeds, quick=quick, engine=engine)
    for claim in spec['claims']:                  # bad claims stop before anything runs
        verdicts.check(claim)
        if claim.get('metric', spec['metric']) not in report_tool.ALL_METRICS:
            raise verdicts.ClaimError(f"claim {claim.get('id')!r}: unknown metric "
                                      f"{claim['metric']!r} (one of {', '.join(report_tool.ALL_METRICS)})")
    if report_only:                 # the claims and the report again, from the runs as they are
        loaded = report_tool.load_results(out)    # nothing is written to the inputs
        return judge(out, spec['claims'], spec['metric'], title=title_of(spec), loaded=loaded)
    sweep_tool.sweep(spec, out, workers=workers, use_ray=use_ray, ray_address=ray_address,
                     resume=resume, progress=progress, log=lambda m: print(m, file=sys.stderr),
                     command=command)
    return judge(out, spec['claims'], spec['metric'], command=command, title=title_of(spec))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/reproduce', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('name', help='a spec in experiments/ (without .yaml)')
    ap.add_argument('--out', help='sweep folder (default runs/reproduce-NAME[-quick])')
    ap.add_argument('--quick', action='store_true', help="the spec's quick (smoke) settings")
    ap.add_argument('--engine', choices=sweep_tool.ENGINES)
    ap.add_argument('--workers', type=int, default=os.cpu_count() or 1)
    ap.add_argument('--ray', nargs='?', const='', default=None, metavar='ADDRESS')
    ap.add_argument('--resume', action='store_true',
                    help='continue the sweep in --out; on a copy of a committed reproduction '
                         '(with more --seeds) only the runs it lacks, after checking that this '
                         'code repeats its runs (docs/reproduction/README.md)')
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
    except (sweep_tool.SpecError, verdicts.ClaimError, ValueError) as exc:
        print(f'reproduce: {exc}', file=sys.stderr)
        return 2
    for r in rows:
        shown = r['verdict'] + (f" (would be {r['would_be']})" if 'would_be' in r else '')
        print(f"{r['id']:<8} {shown:<40} {r.get('ours', '')}")
    print(f'report: {out / "report.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
