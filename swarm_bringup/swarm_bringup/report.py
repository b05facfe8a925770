"""The report of a sweep: runs.jsonl, results.csv, statistics, figures and report.md.

    scripts/report DIR [--metric METRIC] [--title TEXT]
    scripts/report DIR --runs-from-csv        (a folder from before runs.jsonl existed)

Reads DIR/sweep.json and the runs: DIR/runs/*/ (result.json, summary.json and the robots'
records, written by scripts/sweep) or, without them, DIR/runs.jsonl (a committed
reproduction). Nothing it reads is written; a missing input stops with one line before
anything is written. It writes:

* ``runs.jsonl`` (only from run folders): every run's configuration, seed, status,
  metrics, learning curve and diversity per iteration, one JSON object per line;
* ``results.csv``: one row per run (configuration values, seed, status, metrics);
* ``report.md``: per configuration n, mean, std, min, max and the 95 % confidence
  interval of the mean (Student t) of ``--metric`` (default: the spec's ``metric``);
  every pair of configurations that differ in one value only (one factor at a time)
  compared with Welch's t-test (as Fan et al. 2017) and the Mann-Whitney U test, both
  Holm-corrected over the pairs, with the Vargha-Delaney effect size A12; on a
  reproduction folder (its spec has claims) also the verdict table (scripts/reproduce);
* ``learning_curves.png``: best personal-best estimate per iteration (functions engine:
  true value of the best per evaluation spent), as small multiples: one panel per
  configuration with the mean over the seeds and its 95 % confidence band, the other
  configurations of its row in grey, one y scale per row (kept as it is when the runs
  hold no curves);
* ``diversity.png`` (robot engines): the population members' Euclidean and entropic
  diversity per iteration (the particles' current positions, the GA's individuals),
  normalised by the first iteration's (Pugh 2009 Sec. 6, Figs. 8-11);
  ``pbest_diversity.png``: the same of the shared personal bests;
* ``final_boxplot.png``: box plots of the metric per configuration (as Fan et al.'s
  Figs. 3-11), every panel on one y scale.

Every metric axis says which way is better (``BETTER``); an axis is logarithmic only
when its values span more than ``LOG_SPAN`` and its label then says so.

Metrics (per run): ``final_mean`` (the final test of the swarm's best, reference
physics), ``final_batch_mean`` (the batch engine's own final test), ``best_estimate``
(the in-run estimate of the best: Fan et al.'s Table 1 measure), ``selected_retest_mean``
(the final-pool re-test of the selected controller), ``diversity_*`` (of the personal
bests), ``pop_diversity_{euclidean,entropic,eu_minus_en}_{early,final}`` (of the
population members, computed here), ``first_mean`` / ``first_best`` (the first
iteration's population mean and best: random controllers), ``iterations_to_80pct`` (convergence speed),
``iterations``, ``evaluations``, ``sim_time_s``, ``wall_time_s``; of the functions engine
(lower is better): ``true_value`` (noise-free value of the returned best), ``estimate``,
``overestimation`` (true value - estimate), ``iterations``, ``evaluations``.
"""
from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from swarm_pso_node.learning.results import atomic_write_text
from .sweep import ALL_METRICS, POPULATION_METRICS, RUNS_FILE, repo_relative


def curve_metrics(curve: list[dict[str, Any]]) -> dict[str, float | None]:
    """From a robot run's learning curve: the first iteration's population mean and best
    (the random initial controllers' level) and the convergence speed."""
    first = curve[0] if curve and curve[0].get('iteration') == 0 else {}
    out = {'first_mean': first.get('mean'), 'first_best': first.get('best'),
           'iterations_to_80pct': None}
    y = np.array([c['mean'] for c in curve if c.get('mean') is not None], dtype=float)
    if y.size < 10:
        return out
    smooth = np.convolve(y, np.ones(5) / 5, mode='valid')          # smooth[i]: y[i .. i + 4]
    final = float(y[-max(1, y.size // 10):].mean())
    reached = np.nonzero(smooth >= 0.8 * final)[0] if final > 0 else []
    return {**out, 'iterations_to_80pct': float(reached[0] + 5) if len(reached) else None}


def population_diversity(run_dir: Path) -> list[dict[str, Any]]:
    """Per iteration, the Euclidean and entropic diversity (Pugh 2009 Sec. 6.1-6.2) of the
    population members evaluated in it, from the robots' records: the particles' current
    positions (PSO) or the individuals (GA), the same quantity for both. A member is its
    particle index (a homogeneous learner's replicas record the same members); iterations
    some robot has no record of are left out."""
    from swarm_pso_node.learning.diversity import euclidean_diversity, social_entropy
    from swarm_pso_node.learning.results import read_records
    files = sorted(run_dir.glob('robot_*.jsonl'))
    members: dict[int, dict[int, list[float]]] = {}
    seen: dict[int, set[int]] = {}
    for k, path in enumerate(files):
        for r in read_records(path):
            if r.get('type') != 'iteration' or not r.get('particles'):
                continue
            it = int(r['iteration'])
            seen.setdefault(it, set()).add(k)
            for part in r['particles']:
                members.setdefault(it, {})[int(part['particle'])] = part['position']
    rows = []
    for it in sorted(members):
        if len(seen[it]) < len(files) or len(members[it]) < 2:
            continue
        x = np.asarray([members[it][p] for p in sorted(members[it])], dtype=float)
        rows.append({'iteration': it, 'euclidean': euclidean_diversity(x),
                     'entropic': social_entropy(x), 'members': len(x)})
    return rows


def population_metrics(rows: list[dict[str, Any]]) -> dict[str, float | None]:
    """``pop_diversity_*``: normalised by the first iteration's; eu_minus_en = D_eu - D_en
    of the normalised curves (Pugh 2009 Fig. 9)."""
    out: dict[str, float | None] = dict.fromkeys(POPULATION_METRICS)
    if not rows or rows[0]['euclidean'] <= 0 or rows[0]['entropic'] <= 0:
        return out
    for when, row in (('early', rows[len(rows) // 10]), ('final', rows[-1])):
        eu = row['euclidean'] / rows[0]['euclidean']
        en = row['entropic'] / rows[0]['entropic']
        out.update({f'pop_diversity_euclidean_{when}': eu, f'pop_diversity_entropic_{when}': en,
                    f'pop_diversity_eu_minus_en_{when}': eu - en})
    return out


def _from_run_folders(out: Path) -> list[dict[str, Any]]:
    results = []
    for path in sorted((out / 'runs').glob('*/result.json')):
        try:
            r = json.loads(path.read_text())
        except ValueError:
            continue                                  # a run being written
        try:
            summary = json.loads((path.parent / 'summary.json').read_text())
            r['pbest_diversity'] = [{k: row[k] for k in ('iteration', 'euclidean', 'entropic')}
                                    for row in summary.get('diversity_per_iteration') or []]
        except (OSError, ValueError, KeyError):
            pass
        if r.get('curve') and r.get('engine') != 'functions':
            r['metrics'] = {**r.get('metrics', {}), **curve_metrics(r['curve'])}
        pop = population_diversity(path.parent)
        if pop:
            r['population_diversity'] = pop
            r['metrics'] = {**r.get('metrics', {}), **population_metrics(pop)}
        r.pop('exp', None)
        results.append(r)
    return results


def _runs_file(out: Path) -> list[dict[str, Any]]:
    try:
        lines = (out / RUNS_FILE).read_text().splitlines()
    except OSError:
        raise ValueError(f'{out}: no runs (neither runs/*/result.json nor {RUNS_FILE})') from None
    try:
        results = [json.loads(line) for line in lines if line.strip()]
    except ValueError:
        raise ValueError(f'{out}/{RUNS_FILE}: not JSON lines') from None
    for r in results:                # the curve's metrics as of today's definitions
        if r.get('curve') and r.get('engine') != 'functions':
            r['metrics'] = {**r.get('metrics', {}), **curve_metrics(r['curve'])}
    return results


def load_results(out: Path) -> tuple[dict[str, Any], list[dict[str, Any]], str]:
    """(sweep.json, every run's result, where they came from: 'runs' or RUNS_FILE) of a
    sweep folder: its run folders when it has them (with the runs of its RUNS_FILE that
    have no folder: a sweep grown from a committed reproduction), else its RUNS_FILE.
    ValueError (one line) if it is no sweep folder or holds no runs."""
    try:
        meta = json.loads((out / 'sweep.json').read_text())
    except (OSError, ValueError):
        raise ValueError(f'{out}: not a sweep folder (no readable sweep.json)') from None
    results = _from_run_folders(out)
    source = 'runs'
    if results and (out / RUNS_FILE).is_file():
        folders = {r['key'] for r in results}
        results += [r for r in _runs_file(out) if r.get('key') not in folders]
    if not results:
        results = _runs_file(out)
        if not results:
            raise ValueError(f'{out}/{RUNS_FILE}: no runs')
        source = RUNS_FILE
    grid = {'variant': list(meta['spec'].get('variants') or []), **meta['spec']['grid']}

    def order(r: dict[str, Any]) -> tuple:            # the spec's grid order, then the seed
        return (tuple(grid[k].index(v) if v in grid.get(k, []) else len(grid.get(k, []))
                      for k, v in r['config'].items()), r['seed'])
    return meta, sorted(results, key=order), source


def runs_from_csv(out: Path) -> list[dict[str, Any]]:
    """The runs of a folder written before RUNS_FILE existed, from its results.csv: the
    configuration (typed as in the spec's grid), seed, status and metrics; no learning
    curves or diversity per iteration (those were not kept)."""
    meta = json.loads((out / 'sweep.json').read_text())
    spec = meta['spec']
    grid = {**({'variant': list(spec['variants'])} if spec.get('variants') else {}), **spec['grid']}
    with open(out / 'results.csv', newline='') as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        keys = [k for k in reader.fieldnames or [] if k in grid]    # the runs' own order
    results = []
    for row in rows:
        config = {}
        for k in keys:
            if row.get(k, '') != '':
                match = [v for v in grid[k] if str(v) == row[k]]
                config[k] = match[0] if match else row[k]
        metrics = {k: float(row[k]) for k in ALL_METRICS if row.get(k, '') != ''}
        results.append({'key': row['key'], 'config': config, 'seed': int(row['seed']),
                        'status': row['status'], 'metrics': metrics,
                        **({'error': row['error']} if row.get('error') else {})})
    return results


def write_runs(results: list[dict[str, Any]], path: Path) -> None:
    atomic_write_text(path, ''.join(json.dumps(r) + '\n' for r in results))


def label(config: dict[str, Any]) -> str:
    return ', '.join(f'{k}={v}' for k, v in config.items()) or 'base'


def groups(results: list[dict[str, Any]], metric: str) -> dict[str, np.ndarray]:
    """Metric values of the finished runs per configuration, in first-seen order."""
    out: dict[str, list[float]] = {}
    for r in results:
        if r.get('status') == 'ok' and r['metrics'].get(metric) is not None:
            out.setdefault(label(r['config']), []).append(float(r['metrics'][metric]))
    return {k: np.asarray(v) for k, v in out.items()}


def describe(x: np.ndarray) -> dict[str, float]:
    """n, mean, std, min, max and the 95 % t confidence interval of the mean."""
    n = x.size
    mean = float(x.mean())
    std = float(x.std(ddof=1)) if n > 1 else float('nan')
    if n > 1 and std > 0:
        low, high = stats.t.interval(0.95, n - 1, loc=mean, scale=std / math.sqrt(n))
    else:
        low = high = mean
    return {'n': n, 'mean': mean, 'std': std, 'min': float(x.min()), 'max': float(x.max()),
            'ci_low': float(low), 'ci_high': float(high)}


def holm(pvalues: list[float]) -> list[float]:
    """Holm's step-down adjustment (scipy has none): p_(i) * (m - i), kept monotone."""
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted


def compare(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Welch's t-test, Mann-Whitney U (two-sided) and Vargha-Delaney A12 = P(a > b) + P(a = b) / 2."""
    welch = stats.ttest_ind(a, b, equal_var=False)
    mwu = stats.mannwhitneyu(a, b, alternative='two-sided')
    return {'welch_t': float(welch.statistic), 'welch_p': float(welch.pvalue),
            'mwu_u': float(mwu.statistic), 'mwu_p': float(mwu.pvalue),
            'a12': float(mwu.statistic) / (a.size * b.size)}


def pairwise(data: dict[str, np.ndarray],
             configs: dict[str, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """Welch, Mann-Whitney and A12 for pairs of configurations, Holm-corrected over the pairs.

    With ``configs`` (label -> configuration values) only pairs that differ in exactly one
    value are compared (one factor at a time): in a grid of many configurations the other
    pairs confound several factors and would only dilute the correction.
    """
    rows = []
    for (na, a), (nb, b) in itertools.combinations(data.items(), 2):
        if configs is not None:
            ca, cb = configs[na], configs[nb]
            if sum(ca.get(k) != cb.get(k) for k in set(ca) | set(cb)) != 1:
                continue
        if a.size > 1 and b.size > 1:
            rows.append({'a': na, 'b': nb, **compare(a, b)})
    for key in ('welch_p', 'mwu_p'):
        for row, adj in zip(rows, holm([r[key] for r in rows])):
            row[key + '_holm'] = adj
    return rows


def write_csv(results: list[dict[str, Any]], path: Path) -> None:
    keys = list(dict.fromkeys(k for r in results for k in r['config']))
    header = ['key', *keys, 'seed', 'status', *ALL_METRICS, 'error']
    lines = []
    for r in results:
        m = r.get('metrics', {})
        lines.append([r['key'], *(r['config'].get(k, '') for k in keys), r['seed'], r['status'],
                      *('' if m.get(k) is None else m[k] for k in ALL_METRICS), r.get('error', '')])
    import io
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(header)
    writer.writerows(lines)
    atomic_write_text(path, buf.getvalue())


def line_key(configs: list[dict[str, Any]], lines: str | None) -> str:
    """The key whose values are the lines of ``panels`` (the spec's ``lines``, else the last)."""
    keys = list(dict.fromkeys(k for c in configs for k in c))
    return lines if lines in keys else keys[-1] if keys else ''


def panels(configs: list[dict[str, Any]], lines: str | None) -> dict[str, dict[str, dict]]:
    """Small multiples: panel label -> line label -> configuration.

    Lines are the values of one key (the spec's ``lines``, default the last key), panels
    the combinations of the others; up to 8 configurations share one panel.
    """
    keys = list(dict.fromkeys(k for c in configs for k in c))
    if len(configs) <= 8 or not keys:
        return {'': {label(c): c for c in configs}}
    by = line_key(configs, lines)
    out: dict[str, dict[str, dict]] = {}
    for c in configs:
        rest = {k: v for k, v in c.items() if k != by}
        out.setdefault(label(rest) if rest else '', {})[str(c.get(by))] = c
    return out


#: Which way each metric is better (the one place; every figure's metric axis says it):
#: 'higher', 'lower', 'zero' (closer to 0), or None (descriptive: neither is better).
BETTER: dict[str, str | None] = {
    # fitness F of the robot tasks (final tests, in-run estimate, re-test)
    'final_mean': 'higher', 'final_batch_mean': 'higher', 'best_estimate': 'higher',
    'selected_retest_mean': 'higher',
    # the estimate's fall after a transfer
    'transfer_drop': 'lower',
    # the functions engine minimises
    'true_value': 'lower', 'estimate': 'lower', 'overestimation': 'zero',
    # convergence speed
    'iterations_to_80pct': 'lower',
    'first_mean': None, 'first_best': None,       # the random initial controllers
    # descriptive: diversity, neighbourhoods, budgets and times of the run
    **{m: None for m in (*POPULATION_METRICS, 'diversity_euclidean_early',
                         'diversity_euclidean_final', 'diversity_entropic_early',
                         'diversity_entropic_final', 'mean_neighbours', 'iterations',
                         'evaluations', 'sim_time_s', 'wall_time_s')},
}
#: What some metrics are, for the axes (the others are named by their key).
METRIC_TEXT = {'final_mean': 'final-test fitness F', 'final_batch_mean':
               'final-test fitness F (batch engine)', 'best_estimate':
               'in-run best estimate of F', 'selected_retest_mean': 're-test fitness F of the choice',
               'true_value': 'true value of the best',
               'first_mean': 'first iteration: population mean F',
               'first_best': 'first iteration: best F',
               'iterations_to_80pct': 'iterations to 80 % of the final level'}
_BETTER_TEXT = {'higher': 'higher is better', 'lower': 'lower is better',
                'zero': 'closer to 0 is better', None: 'descriptive: neither is better'}
#: What the learning curves show, per engine: the metric they are a curve of.
CURVE_OF = {'functions': ('true_value', 'true value of the best'),
            'robots': ('best_estimate', 'best personal-best estimate F')}
#: Values spanning more than this factor get a log axis (and the label says so).
LOG_SPAN = 100.0


def axis_label(metric: str, what: str | None = None, log: bool = False) -> str:
    """A metric axis' label: what it is, which way is better, and a log scale if any."""
    what = what or (f'{METRIC_TEXT[metric]}: {metric}' if metric in METRIC_TEXT else metric)
    return f"{what} ({_BETTER_TEXT[BETTER[metric]]}{', log scale' if log else ''})"


def _needs_log(values: list[np.ndarray]) -> bool:
    v = np.concatenate([np.ravel(x) for x in values]) if values else np.array([])
    v = v[np.isfinite(v)]
    return bool(v.size) and bool((v > 0).all()) and float(v.max() / v.min()) > LOG_SPAN


def _mean_band(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over the runs (rows) and its 95 % t confidence band (none for one run)."""
    mean = y.mean(axis=0)
    if len(y) < 2:
        return mean, mean, mean
    half = stats.t.ppf(0.975, len(y) - 1) * y.std(axis=0, ddof=1) / math.sqrt(len(y))
    return mean, mean - half, mean + half


def _limits(arrays: list[np.ndarray], log: bool,
            means: list[np.ndarray] | None = None) -> tuple[float, float]:
    """y limits holding ``arrays``; with ``means``, bands reach at most half the means'
    span beyond them (a band of very few runs runs off the panel, the lines stay legible)."""
    v = np.concatenate([np.ravel(a) for a in arrays])
    v = v[np.isfinite(v)]
    low, high = float(v.min()), float(v.max())
    if means is not None and not log:
        m = np.concatenate([np.ravel(a) for a in means])
        m = m[np.isfinite(m)]
        lo, hi = float(m.min()), float(m.max())
        low, high = max(low, lo - 0.5 * (hi - lo)), min(high, hi + 0.5 * (hi - lo))
    if log:
        return low / 1.15, high * 1.15
    pad = 0.05 * (high - low) or 0.05 * abs(high) or 0.05
    return low - pad, high + pad


def facets_figure(rows: list[tuple[str, dict[str, tuple[np.ndarray, np.ndarray]]]],
                  title: str, what: str, y_label: str, x_label: str, log: bool | None = None):
    """Small multiples of curves: one panel per (row, line), each with its mean and its
    95 % band, the row's other lines in grey behind it; the panels of a row share one y
    scale (they are the ones compared). ``rows``: (row label, {line: (x, runs x points)});
    a single row wraps over up to 4 columns (one scale for all, no row label).
    ``y_label``: for ``axis_label``'s text, with the log scale added when used."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    wrap = len(rows) == 1            # one row (no other key): a grid, no row label
    width = min(4, len(rows[0][1])) if wrap else max(len(lines) for _r, lines in rows)
    places: list[tuple[int, int, str, str]] = []         # (grid row, col, row label, line)
    for r, (row, lines) in enumerate(rows):
        for c, line in enumerate(lines):
            places.append((c // width, c % width, row, line) if wrap else (r, c, row, line))
    height = max(p[0] for p in places) + 1
    if log is None:
        log = _needs_log([y for _r, lines in rows for _x, y in lines.values()])
    fig, axes = plt.subplots(height, width, figsize=(2.9 * width + 0.8, 2.0 * height + 1.0),
                             dpi=100, squeeze=False, sharex=True, layout='constrained')
    used = set()
    lines_of = {row: list(lines) for row, lines in rows}
    bands: dict[str, list[np.ndarray]] = {}
    centres: dict[str, list[np.ndarray]] = {}
    stats_of: dict[tuple[str, str], tuple] = {}
    for row, lines in rows:
        for line, (x, y) in lines.items():
            mean, low, high = _mean_band(y)
            stats_of[row, line] = (x, mean, low, high, len(y))
            bands.setdefault(row, []).extend([low, high])
            centres.setdefault(row, []).append(mean)
    counts = set()
    for gr, gc, row, line in places:
        ax = axes[gr][gc]
        used.add((gr, gc))
        for other in lines_of[row]:              # the row's other lines, for comparison
            if other != line:
                ax.plot(stats_of[row, other][0], stats_of[row, other][1], color='0.78', lw=0.8)
        x, mean, low, high, n = stats_of[row, line]
        counts.add(n)
        ax.fill_between(x, low, high, color='C0', alpha=0.25, lw=0)
        ax.plot(x, mean, color='C0', lw=1.4)
        ax.set_title(f'{line} (n={n})', fontsize=8)
        if log:
            ax.set_yscale('log')
        ax.set_ylim(*_limits(bands[row], log, centres[row]))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True, nbins=5))
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if not wrap and gc == len(lines_of[row]) - 1 and len(rows) > 1:
            ax.text(1.04, 0.5, _short(row), transform=ax.transAxes, rotation=-90,
                    va='center', ha='left', fontsize=7, multialignment='center')
    for gr in range(height):
        for gc in range(width):
            if (gr, gc) not in used:
                axes[gr][gc].set_visible(False)
            elif (gr + 1, gc) not in used:        # the lowest of its column: x ticks
                axes[gr][gc].xaxis.set_tick_params(labelbottom=True)
    grey = "the other panels' means" if wrap else "the other lines of the panel's row"
    n_text = f'n = {counts.pop()} runs each' if len(counts) == 1 else 'n runs per panel'
    fig.suptitle(f'{title}\n{what}: mean with its 95 % confidence band ({n_text}); '
                 f'grey: {grey}', fontsize=10)
    fig.supxlabel(x_label, fontsize=9)
    y_label = y_label[:-1] + ', log scale)' if log and y_label.endswith(')') else y_label
    fig.supylabel(_fit(y_label, 2.0 * height + 1.0), fontsize=9)
    return fig


def _fit(text: str, inches: float) -> str:
    """An axis label wrapped to fit along ``inches`` (9 pt: about 11 characters an inch)."""
    import textwrap
    return textwrap.fill(text, max(20, int(11 * inches)), break_on_hyphens=False)


def _short(text: str, width: int = 24) -> str:
    """A row label that fits beside a panel: keys without their section, wrapped."""
    import re
    import textwrap
    return textwrap.fill(re.sub(r'[\w]+\.(?=[\w.]*=)', '', text), width)


def curves_figure(results: list[dict[str, Any]], title: str, functions: bool = False,
                  lines: str | None = None):
    """The learning curves as small multiples (``facets_figure``): rows are the spec's
    panels (``panels``), columns its lines."""
    curves: dict[str, list[list[float]]] = {}
    xs: dict[str, list[float]] = {}
    configs: dict[str, dict] = {}
    for r in results:
        if r.get('status') == 'ok' and r.get('curve'):
            name = label(r['config'])
            configs[name] = r['config']
            curves.setdefault(name, []).append([c['best'] for c in r['curve']])
            xs.setdefault(name, [c.get('evaluations_per_particle', c['iteration'] + 1)
                                 for c in r['curve']])
    rows = []
    for panel, members in panels(list(configs.values()), lines).items():
        row = {}
        for line_name, config in members.items():
            name = label(config)
            length = min(len(c) for c in curves[name])
            y = np.array([c[:length] for c in curves[name]])
            x = np.asarray(xs[name][:length]) if functions else np.arange(1, length + 1)
            row[line_name] = (x, y)
        rows.append((panel, row))
    metric, what = CURVE_OF['functions' if functions else 'robots']
    return facets_figure(rows, title, f'{what} per {"evaluation" if functions else "iteration"}',
                         axis_label(metric, what),
                         'evaluations per particle' if functions else 'iteration')


def plot_curves(results: list[dict[str, Any]], path: Path, title: str,
                functions: bool = False, lines: str | None = None) -> None:
    _save(curves_figure(results, title, functions, lines), path)


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt
    fig.savefig(path)
    plt.close(fig)


def box_figure(data: dict[str, np.ndarray], configs: dict[str, dict], metric: str, title: str,
               lines: str | None = None):
    """Box plots of ``metric`` per configuration, one panel per spec panel, all panels
    on one y scale (log only when the values span more than LOG_SPAN, and then said)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    layout = panels([configs[name] for name in data], lines)
    cols = min(len(layout), 4)
    rows = math.ceil(len(layout) / cols)
    widest = max(len(m) for m in layout.values())
    log = _needs_log(list(data.values()))
    fig, axes = plt.subplots(rows, cols, figsize=(max(3.2, 0.75 * widest + 1.2) * cols + 0.8,
                                                  3.0 * rows + 1.0),
                             dpi=100, squeeze=False, sharey=True, layout='constrained')
    flat = list(axes.flat)
    sizes = set()
    for ax, (panel, members) in zip(flat, layout.items()):
        values = [data[label(c)] for c in members.values()]
        sizes |= {v.size for v in values}
        ax.boxplot(values)
        long = max(len(n) for n in members) > 8
        ax.set_xticks(range(1, len(members) + 1),
                      [f'{n}\nn={v.size}' for n, v in zip(members, values)],
                      rotation=30 if long else 0, ha='right' if long else 'center', fontsize=7)
        if panel:
            ax.set_title(panel, fontsize=8)
        if log:
            ax.set_yscale('log')
        ax.tick_params(axis='y', labelsize=7)
        ax.grid(alpha=0.3, axis='y')
    for ax in flat[len(layout):]:
        ax.set_visible(False)
    n_text = f'n = {sizes.pop()} runs each' if len(sizes) == 1 else 'n under each box'
    fig.suptitle(f'{title}\n{metric} per configuration: median, quartiles, whiskers to '
                 f'1.5 IQR ({n_text})', fontsize=10)
    fig.supylabel(_fit(axis_label(metric, log=log), 3.0 * rows + 1.0), fontsize=9)
    if len(layout) > 1:
        fig.supxlabel(line_key([configs[name] for name in data], lines), fontsize=9)
    return fig


def plot_box(data: dict[str, np.ndarray], configs: dict[str, dict], path: Path, metric: str,
             title: str, lines: str | None = None) -> None:
    _save(box_figure(data, configs, metric, title, lines), path)


def diversity_curves(results: list[dict[str, Any]],
                     field: str = 'population_diversity') -> dict[str, list[np.ndarray]]:
    """Per configuration, each run's diversity per iteration (Euclidean, entropic),
    normalised by the first iteration's as Pugh & Martinoli 2009 Sec. 6.2: of the population
    members (``population_diversity``) or of the shared personal bests (``pbest_diversity``)."""
    found: dict[str, list[np.ndarray]] = {}
    for r in results:
        rows = r.get(field) or []
        d = np.array([[row['euclidean'], row['entropic']] for row in rows], dtype=float)
        if len(d) and (d[0] > 0).all():
            found.setdefault(label(r['config']), []).append(d / d[0])
    return found


def diversity_figure(curves: dict[str, list[np.ndarray]], configs: dict[str, dict],
                     title: str, lines: str | None = None):
    """Like Pugh 2009 Figs. 8, 10, 11 as small multiples: mean normalised diversity per
    iteration with its 95 % band, per spec panel a row of Euclidean and one of entropic."""
    rows = []
    for panel, members in panels([configs[name] for name in curves], lines).items():
        for k, kind in enumerate(('Euclidean', 'entropic')):
            row = {}
            for line_name, config in members.items():
                runs = curves[label(config)]
                length = min(len(x) for x in runs)
                y = np.array([x[:length, k] for x in runs])
                row[line_name if panel else label(config)] = (np.arange(1, length + 1), y)
            rows.append((f'{kind}: {panel}' if panel else kind, row))
    return facets_figure(rows, title, 'diversity per iteration',
                         axis_label('pop_diversity_euclidean_final',
                                    'diversity / its value at the first iteration'),
                         'iteration', log=False)


def plot_diversity(curves: dict[str, list[np.ndarray]], configs: dict[str, dict], path: Path,
                   title: str, lines: str | None = None) -> None:
    _save(diversity_figure(curves, configs, title, lines), path)


def _fmt(x: Any, digits: int = 3) -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return '-'
        return f'{x:.2g}' if abs(x) < 10 ** -digits and x != 0 else f'{x:.{digits}f}'
    return str(x)


def _statistics(metric: str, table: dict[str, dict[str, float]], pairs: list[dict[str, Any]],
                heading: bool = False) -> list[str]:
    """report.md's per-configuration table and pairwise comparisons of one metric."""
    lines = [f'## {metric} per configuration', '',
             '| configuration | n | mean | std | min | max | 95 % CI |', '|---|---|---|---|---|---|---|']
    for name, d in table.items():
        lines.append(f"| {name} | {d['n']} | {_fmt(d['mean'])} | {_fmt(d['std'])} | "
                     f"{_fmt(d['min'])} | {_fmt(d['max'])} | [{_fmt(d['ci_low'])}, {_fmt(d['ci_high'])}] |")
    if pairs:
        lines += ['', f"## Pairwise comparisons{f' of {metric}' if heading else ''}", '',
                  'Pairs of configurations that differ in one value. Welch\'s t-test and '
                  'Mann-Whitney U (two-sided), p-values Holm-corrected over these pairs; A12 = P(a > b) (0.5: no effect; 0.56 / 0.64 / 0.71: small / medium '
                  '/ large).', '',
                  '| a | b | Welch t | p (Holm) | U | p (Holm) | A12 |', '|---|---|---|---|---|---|---|']
        for p in pairs:
            lines.append(f"| {p['a']} | {p['b']} | {p['welch_t']:.2f} | {_fmt(p['welch_p_holm'])} | "
                         f"{p['mwu_u']:.0f} | {_fmt(p['mwu_p_holm'])} | {p['a12']:.2f} |")
    return lines


def report(out: Path, metric: str | None = None, title: str | None = None,
           loaded: tuple[dict[str, Any], list[dict[str, Any]], str] | None = None) -> dict[str, Any]:
    """Write results.csv, report.md and the figures (and RUNS_FILE when the runs came from
    the run folders: never over the input it was read from); return the statistics.
    ``loaded``: what ``load_results(out)`` returned, if the caller has it."""
    meta, results, source = loaded or load_results(out)
    spec = meta['spec']
    metric = metric or spec.get('metric', 'final_mean')
    if metric not in ALL_METRICS:
        raise ValueError(f'unknown metric {metric!r} (one of {", ".join(ALL_METRICS)})')
    title = title or spec.get('name', out.name)
    data = groups(results, metric)
    table = {name: describe(x) for name, x in data.items()}
    configs = {label(r['config']): r['config'] for r in results}
    pairs = pairwise(data, configs)
    if source == 'runs':
        write_runs(results, out / RUNS_FILE)
    write_csv(results, out / 'results.csv')
    curves = any(r.get('curve') for r in results)
    if curves:          # (runs rebuilt from an old results.csv have none: keep the figure)
        plot_curves(results, out / 'learning_curves.png', title,
                    functions=spec['engine'] == 'functions', lines=spec.get('lines'))
    if data:
        plot_box(data, configs, out / 'final_boxplot.png', metric, title, lines=spec.get('lines'))
    diversity = diversity_curves(results, 'population_diversity')
    if diversity:
        plot_diversity(diversity, configs, out / 'diversity.png',
                       f'{title}: diversity of the population members', lines=spec.get('lines'))
    pbest_diversity = diversity_curves(results, 'pbest_diversity')
    if pbest_diversity:
        plot_diversity(pbest_diversity, configs, out / 'pbest_diversity.png',
                       f'{title}: diversity of the shared personal bests', lines=spec.get('lines'))
    failed = [r for r in results if r.get('status') != 'ok']
    lines = [f'# {title}', '']
    if spec.get('description'):
        lines += [spec['description'], '']
    if meta.get('note'):
        lines += [f"Note: {meta['note']}.", '']
    lines += [f"Sweep `{repo_relative(spec.get('spec_file', ''))}` on the `{spec['engine']}` engine, "
              f"{len(spec['seeds'])} seeds per configuration; commit {meta.get('git_commit')}"
              f"{' (uncommitted changes)' if meta.get('git_dirty') else ''}; "
              f"{sum(1 for r in results if r.get('status') == 'ok')} runs finished, "
              f"{len(failed)} failed.", '']
    lines += _statistics(metric, table, pairs)
    for extra in spec.get('also') or []:          # the spec's other metrics, the same way
        extra_data = groups(results, extra)
        lines += ['', *_statistics(extra, {n: describe(x) for n, x in extra_data.items()},
                                   pairwise(extra_data, configs), heading=True)]
    if curves or (out / 'learning_curves.png').is_file():
        lines += ['', '![learning curves](learning_curves.png)', '']
    if data:
        lines += [f'![{metric}](final_boxplot.png)', '']
    if diversity:
        lines += ['![diversity of the population members (Pugh 2009 Sec. 6)](diversity.png)', '']
    if pbest_diversity:
        lines += ['![diversity of the shared personal bests](pbest_diversity.png)', '']
    if failed:
        lines += ['## Failed runs', ''] + [f"- {label(r['config'])}, seed {r['seed']}: {r.get('error')}"
                                          for r in failed] + ['']
    atomic_write_text(out / 'report.md', '\n'.join(lines))
    return {'table': table, 'pairs': pairs, 'failed': len(failed)}
