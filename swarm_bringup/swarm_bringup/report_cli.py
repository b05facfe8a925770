"""``scripts/report DIR``: a sweep's report (``report.py``) or, on a reproduction folder,
its report with the verdict table (``reproduce.py``). The command line sits above both, so
that the report never imports the reproductions."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import report
from .reproduce import current_claims, judge


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/report', description=report.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('dir', help='a sweep folder (scripts/sweep --out DIR)')
    ap.add_argument('--metric', choices=report.ALL_METRICS,
                    help="metric of the tables and box plots (default: the spec's metric, "
                    'else final_mean)')
    ap.add_argument('--title', help='report title (default: the spec name)')
    ap.add_argument('--runs-from-csv', action='store_true',
                    help=f'only write DIR/{report.RUNS_FILE} from DIR/results.csv (a folder '
                    f'from before {report.RUNS_FILE} existed; no learning curves), unless it '
                    'exists')
    args = ap.parse_args(argv)
    out = Path(args.dir)
    if args.runs_from_csv:
        if (out / report.RUNS_FILE).exists():
            print(f'report: {out / report.RUNS_FILE} exists; not overwritten', file=sys.stderr)
            return 2
        try:
            runs = report.runs_from_csv(out)
        except (OSError, ValueError, KeyError) as exc:
            print(f'report: {out}: cannot read sweep.json and results.csv ({exc})', file=sys.stderr)
            return 2
        report.write_runs(runs, out / report.RUNS_FILE)
        print(f'report: {len(runs)} runs -> {out / report.RUNS_FILE}')
        return 0
    try:
        loaded = report.load_results(out)     # a missing input stops here, before any write
        if loaded[0]['spec'].get('claims') or (out / 'claims.json').is_file():
            # a reproduction: its verdict table is part of its report
            claims, metric, title = current_claims(loaded[0])
            judge(out, claims, metric, title=args.title or title, report_metric=args.metric,
                  loaded=loaded)
            configs = {json.dumps(r.get('config', {}), sort_keys=True) for r in loaded[1]}
            print(f'report: {len(configs)} configurations, {len(claims)} claims judged -> '
                  f'{out / "report.md"}')
            return 0
        result = report.report(out, args.metric, args.title, loaded=loaded)
    except ValueError as exc:
        print(f'report: {exc}', file=sys.stderr)
        return 2
    print(f"report: {len(result['table'])} configurations -> {out / 'report.md'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
