"""Sweeps: a grid of configurations x seeds, run by an engine on a local pool or on Ray.

    scripts/sweep SPEC.yaml --out DIR [--engine batch|inprocess|ros|functions] [--workers N]
                 [--ray [ADDRESS]] [--resume] [--seeds N] [--quick]

A spec (YAML) names a base experiment, fixed overrides, a grid of overrides and the
seeds; every key is an experiment key as for ``--set`` (validated the same way)::

    name: pso_vs_gwo
    base: configs/fan2017_pso.yaml       # relative to the repository (or the spec's folder)
    set: [learning.iterations=20]        # applied to every run
    variants:                            # optional: named sets of overrides
      nr: [optimiser.algorithm=pso_nr]
      doubled_iterations: [optimiser.algorithm=pso, learning.iterations=60]
    grid:                                # every variant x grid combination is one
      robots: [4, 10]                    # configuration
    seeds: 30                            # 30 seeds 1..30, or a list of seeds
    exclude:                             # optional: configurations left out of the product
      - {variant: doubled_iterations, robots: 10}      # (a list of values matches any)
    quick: {set: [learning.iterations=2, learning.final_runs=4], seeds: 2}   # --quick
    engine: batch                        # default engine (--engine overrides)
    metric: final_mean                   # what the report and the claims compare by default
    also: [first_mean]                   # more metrics the report tabulates and compares
    lines: variant                       # figures: one line (box) per value of this key, one
                                         # panel per combination of the others (default: last key)

Each run lives in DIR/runs/<key>/, key = hash of its resolved configuration and seed
(values equal to the schema's defaults left out, so a key added later keeps the keys), with the engine's usual outputs (summary.json, robot_<k>.jsonl, fitness.png,
best_controller.yaml) and ``result.json`` (status, metrics, the grid values). A run's
folder is written under a temporary name and renamed when complete, so a sweep killed
at any point and started again with ``--resume`` skips finished runs and redoes the
rest; a failed run is recorded with its error (status 'failed') and retried on resume.
A folder without run folders but with the RUNS_FILE its report wrote (a committed
reproduction) grows with ``--resume`` too: its runs count as done once one run per
configuration, run again first, repeats every metric (else the sweep stops, naming the
run: the code changed its results), and the report keeps every run of it.
DIR/sweep.json holds the resolved spec, the git commit, the package versions and the
sweep's wall time (summed over resumed invocations).

Engines: ``batch`` (many arenas in one vectorised step, final test in PyBullet),
``inprocess`` (PyBullet, one process), ``ros`` (the real processes through
scripts/run_swarm.sh) and ``functions`` (the optimiser on the experiment's noisy
benchmark function, section ``benchmark``: no robots, lecture W11).

Executors: a local process pool (``--workers``, default the number of cores) or Ray
tasks (``--ray``: a local Ray instance started and stopped here; ``--ray HOST:PORT`` or
``RAY_ADDRESS``: an existing cluster from ``ray start --head``). The records do not
depend on the executor (the engines are deterministic); wall times do.

On Ray a task runs its runs in a scratch folder of its node and sends each run folder
back compressed (a tar.gz in pieces of at most 8 MiB, streamed through Ray's object
store) or, with ``--store PATH``, through a folder that the driver and every node
share; the driver checks each archive's SHA-256 and renames it into DIR/runs/<key>/,
so ``--resume`` and ``scripts/report`` see the same tree as after a local sweep. At
start and in every task the node's project version (git commit, a hash of the project's
sources, Python and package versions) is compared with the driver's: a difference
stops the sweep with one line. A task lost to a node or worker failure is retried by
Ray (``--max-retries``) and counted; a run whose files did not reach the driver
intact counts as failed (redone by ``--resume``). See docs/cluster.md.
"""
from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import itertools
import json
import math
import os
import shutil
import socket
import subprocess
import sys
import tarfile
import tempfile
import time
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.results import atomic_write_text, read_records
from swarm_pso_node.learning.run_folder import collect, write_run

ROOT = Path(__file__).resolve().parents[2]      # the repository (packages are symlinked)
ENGINES = ('batch', 'inprocess', 'ros', 'functions')
SPEC_KEYS = {'name', 'description', 'paper', 'base', 'set', 'variants', 'grid', 'exclude', 'seeds',
             'quick', 'engine', 'chunk', 'metric', 'also', 'lines', 'claims'}
#: Per-run metrics in result.json: of the robot engines (see ``metrics``) and of the
#: functions engine (``swarm_driver.run_benchmark``; lower is better there).
ROBOT_METRICS = ('final_mean', 'final_batch_mean', 'best_estimate', 'selected_retest_mean',
                 'diversity_euclidean_early', 'diversity_euclidean_final',
                 'diversity_entropic_early', 'diversity_entropic_final', 'mean_neighbours',
                 'transfer_drop',
                 'iterations', 'evaluations', 'sim_time_s', 'wall_time_s')
FUNCTION_METRICS = ('true_value', 'estimate', 'overestimation', 'iterations', 'evaluations')
METRICS = tuple(dict.fromkeys(ROBOT_METRICS + FUNCTION_METRICS))
#: Per-run metrics the report computes from the robots' records (Pugh & Martinoli 2009
#: Sec. 6: diversity of the population members, normalised by the first iteration's;
#: ``early`` is the iteration at a tenth of the run, as the personal-best ``diversity_*``).
POPULATION_METRICS = tuple(f'pop_diversity_{kind}_{when}' for kind in ('euclidean', 'entropic',
                                                                      'eu_minus_en')
                           for when in ('early', 'final'))
#: ... and from a run's learning curve (report.curve_metrics): the first iteration's
#: population mean and best (random controllers), and the convergence speed (Pugh 2006
#: Figs. 4, 7, 10): the first iteration (1-based) at which the population's average
#: fitness, as a 5-iteration running mean, reaches 80 % of its final level (the mean over
#: the last tenth of the run).
CURVE_METRICS = ('first_mean', 'first_best', 'iterations_to_80pct')
ALL_METRICS = METRICS + POPULATION_METRICS + CURVE_METRICS
PACKAGES = ('numpy', 'scipy', 'pybullet', 'ray', 'matplotlib', 'PyYAML', 'ros-jazzy-rclpy')


#: What a cluster node must have identical to the driver: every file of these (the
#: project's packages, its configurations and scripts, the pinned requirements).
SOURCE_PARTS = ('swarm_pso_node', 'sim_bridge', 'swarm_bringup', 'hw_bridge', 'msgs', 'configs',
                'scripts', 'requirements.txt')
#: The complete per-run results of a sweep folder, one JSON object per line (written by
#: the report): everything its report and claims need (configuration, seed, status,
#: metrics, learning curve, diversity per iteration), so that a copy without the run
#: folders (docs/reproduction/NAME) can be reported, judged and grown again.
RUNS_FILE = 'runs.jsonl'
PIECE_BYTES = 8 << 20            # a run's archive travels to the driver in pieces of this size


class SpecError(ValueError):
    pass


class ClusterError(SpecError):
    """A cluster that cannot run this sweep: another project version on a node, an
    unusable ``--store``, no node with CPUs. Stops the sweep with one line."""


@dataclass
class Run:
    key: str
    config: dict[str, Any]          # the grid values of this run's configuration
    label: str                      # e.g. "optimiser.algorithm=pso robots=4"
    exp: dict[str, Any]             # the resolved experiment (seed included)
    seed: int


# ---------------------------------------------------------------------- the spec
def load_spec(path: str | Path, *, seeds: int | None = None, quick: bool = False,
              engine: str | None = None) -> dict[str, Any]:
    """Read and check a spec; the resolved copy (seeds a list, quick applied)."""
    path = Path(path)
    try:
        spec = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SpecError(f'cannot read spec {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise SpecError(f'{path}: not valid YAML: {exc}') from None
    if not isinstance(spec, dict):
        raise SpecError(f'{path}: expected a mapping at the top level')
    unknown = set(spec) - SPEC_KEYS
    if unknown:
        raise SpecError(f'{path}: unknown key(s) {sorted(unknown)} (known: {sorted(SPEC_KEYS)})')
    if 'base' not in spec:
        raise SpecError(f'{path}: no base experiment (base: configs/....yaml)')
    base = Path(spec['base'])
    for candidate in (base, path.parent / base, ROOT / base):
        if candidate.is_file():
            base = candidate.resolve()
            break
    else:
        raise SpecError(f"{path}: base experiment {spec['base']} not found")
    grid = spec.get('grid', {}) or {}
    variants = spec.get('variants', {}) or {}
    if not isinstance(variants, dict) or not all(isinstance(v, list) for v in variants.values()):
        raise SpecError(f'{path}: variants must map names to lists of key=value overrides')
    if not isinstance(grid, dict) or not (grid or variants):
        raise SpecError(f'{path}: the grid is empty (grid: {{key: [values, ...]}})')
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SpecError(f'{path}: grid.{key} must be a non-empty list of values')
    fixed = list(spec.get('set', []) or [])
    q = spec.get('quick', {}) or {}
    if quick:
        if set(q) - {'set', 'seeds', 'grid'}:
            raise SpecError(f"{path}: quick may only hold set, seeds and grid")
        fixed += list(q.get('set', []) or [])
        grid = {**grid, **(q.get('grid') or {})}
    n_seeds = seeds if seeds is not None else (q.get('seeds') if quick and 'seeds' in q
                                               else spec.get('seeds', 10))
    if isinstance(n_seeds, list):
        seed_list = [int(s) for s in n_seeds]
    elif isinstance(n_seeds, int) and not isinstance(n_seeds, bool) and n_seeds >= 1:
        seed_list = list(range(1, n_seeds + 1))
    else:
        raise SpecError(f'{path}: seeds must be a count >= 1 or a list of seeds, got {n_seeds!r}')
    engine = engine or spec.get('engine', 'batch')
    if engine not in ENGINES:
        raise SpecError(f'unknown engine {engine!r} (one of {", ".join(ENGINES)})')
    metric = spec.get('metric', 'true_value' if engine == 'functions' else 'final_mean')
    allowed = FUNCTION_METRICS if engine == 'functions' else ROBOT_METRICS
    if metric not in allowed:
        raise SpecError(f'{path}: metric {metric!r} is not one of the {engine} engine\'s '
                        f'({", ".join(allowed)})')
    also = spec.get('also', []) or []
    known = FUNCTION_METRICS if engine == 'functions' else ROBOT_METRICS + POPULATION_METRICS + CURVE_METRICS
    if not isinstance(also, list) or any(m not in known for m in also):
        raise SpecError(f'{path}: also must be a list of metrics to report beside {metric} '
                        f'(of {", ".join(known)}), got {also!r}')
    lines = spec.get('lines')
    if lines is not None and lines not in set(grid) | ({'variant'} if variants else set()):
        raise SpecError(f'{path}: lines must be a grid key or variant, got {lines!r}')
    exclude = spec.get('exclude', []) or []
    if not isinstance(exclude, list) or not all(isinstance(e, dict) and e for e in exclude):
        raise SpecError(f'{path}: exclude must be a list of non-empty mappings '
                        '(configuration values to leave out)')
    resolved = {'name': spec.get('name', path.stem), 'description': spec.get('description', ''),
                'paper': spec.get('paper', ''), 'base': str(base), 'set': fixed,
                'variants': variants, 'grid': grid, 'exclude': exclude,
                'claims': spec.get('claims', []) or [], 'metric': metric, 'also': also,
                'lines': spec.get('lines'),
                'seeds': seed_list, 'engine': engine, 'quick': quick,
                'chunk': int(spec.get('chunk', 16)), 'spec_file': str(path.resolve())}
    if not expand(resolved):                  # every key and value checked now
        raise SpecError(f'{path}: exclude leaves no configuration to run')
    return resolved


def run_key(exp: dict[str, Any]) -> str:
    """Hash of a resolved experiment without the values that are the schema's defaults,
    so that a key added to the schema later (with a default) keeps existing sweeps'
    keys and ``--resume`` finds their runs."""
    defaults = experiment.defaults()
    own = {}
    for key, value in exp.items():
        if isinstance(value, dict):
            section = {k: v for k, v in value.items() if defaults.get(key, {}).get(k, object()) != v}
            if section:
                own[key] = section
        elif defaults.get(key, object()) != value:
            own[key] = value
    text = json.dumps(own, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def expand(spec: dict[str, Any]) -> list[Run]:
    """Every (configuration, seed) of the spec: variants x grid order, then seed order."""
    keys = list(spec['grid'])
    variants = spec.get('variants') or {None: []}
    runs = []
    for variant, values in itertools.product(variants, itertools.product(*(spec['grid'][k] for k in keys))):
        overrides = (list(spec['set']) + list(variants[variant])
                     + [f'{k}={_yaml_scalar(v)}' for k, v in zip(keys, values)])
        try:
            base = experiment.load(spec['base'], overrides)
        except ValueError as exc:
            raise SpecError(f"{spec['name']}: {exc}") from None
        config = ({'variant': variant} if variant is not None else {}) | dict(zip(keys, values))
        if any(excluded(config, e) for e in spec.get('exclude', [])):
            continue
        label = ' '.join(f'{k}={v}' for k, v in config.items())
        for seed in spec['seeds']:
            exp = experiment.validate({**base, 'seed': seed})
            runs.append(Run(run_key(exp), config, label, exp, seed))
    return runs


def excluded(config: dict[str, Any], rule: dict[str, Any]) -> bool:
    """Does an ``exclude`` entry match a configuration (a list value matches any of it)?"""
    def matches(key: str, want: Any) -> bool:
        return config.get(key) in (want if isinstance(want, list) else [want])
    return all(key in config and matches(key, want) for key, want in rule.items())


def _yaml_scalar(v: Any) -> str:
    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()


# ---------------------------------------------------------------------- one chunk
def run_chunk(engine: str, runs: list[tuple[str, dict, dict, int]], out: str) -> list[dict]:
    """Run (key, config, exp, seed) items with one engine; write their folders; results.

    Runs in a worker (pool or Ray). A batch-engine chunk is one batch; if it fails,
    its runs are retried one by one so that one bad run does not take the others.
    """
    root = Path(out) / 'runs'
    root.mkdir(parents=True, exist_ok=True)
    if engine == 'batch' and len(runs) > 1:
        try:
            return _run_batch_chunk(runs, root)
        except Exception:                                  # isolate the failing run
            pass
    results = []
    for item in runs:
        try:
            if engine == 'batch':
                results.extend(_run_batch_chunk([item], root))
            elif engine == 'functions':
                results.append(_run_function(item, root))
            else:
                results.append(_run_single(engine, item, root))
        except Exception as exc:
            results.append(_write_failure(root, item, exc))
    return results


def _tmp_dir(root: Path, key: str) -> Path:
    tmp = root / f'.{key}.tmp'
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    return tmp


def _run_batch_chunk(items: list[tuple[str, dict, dict, int]], root: Path) -> list[dict]:
    from sim_bridge.batch import run_batch
    tmps = [_tmp_dir(root, key) for key, _c, _e, _s in items]
    start = time.monotonic()
    run_batch([(exp, seed) for _k, _c, exp, seed in items], out_dirs=tmps)
    wall = (time.monotonic() - start) / len(items)
    return [_finish(root, tmp, item, wall, 'batch') for tmp, item in zip(tmps, items)]


def _run_single(engine: str, item: tuple[str, dict, dict, int], root: Path) -> dict:
    key, _config, exp, _seed = item
    tmp = _tmp_dir(root, key)
    start = time.monotonic()
    if engine == 'inprocess':
        from sim_bridge.inprocess import run_in_process
        write_run(exp, tmp)
        run_in_process(exp, tmp)
    else:                                      # ros: the real processes, via the launcher
        config = tmp / 'config.yaml'
        atomic_write_text(config, yaml.safe_dump(exp, sort_keys=False))
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        env.pop('ROS_DOMAIN_ID', None)         # the launcher claims a free domain per run
        res = subprocess.run(['bash', str(ROOT / 'scripts' / 'run_swarm.sh'), '--config',
                              str(config), '--out', str(tmp)], env=env, capture_output=True,
                             text=True, stdin=subprocess.DEVNULL)
        if res.returncode != 0:
            tail = (res.stderr or res.stdout).strip().splitlines()[-3:]
            raise RuntimeError(f'run_swarm.sh exited {res.returncode}: ' + ' | '.join(tail))
    return _finish(root, tmp, item, time.monotonic() - start, engine)


def _run_function(item: tuple[str, dict, dict, int], root: Path) -> dict:
    from swarm_pso_node.learning.swarm_driver import run_benchmark
    key, config, exp, seed = item
    tmp = _tmp_dir(root, key)
    start = time.monotonic()
    out = run_benchmark(exp)
    particles = out['particles']
    atomic_write_text(tmp / 'config.yaml', yaml.safe_dump(exp, sort_keys=False))
    atomic_write_text(tmp / 'benchmark.json', json.dumps(
        {k: out[k] for k in ('algorithm', 'seed', 'config', 'benchmark', 'metrics', 'rejected')}
        | {'best_position': out['final']['best_position'],
           'wall_time_s': time.monotonic() - start}, indent=1))
    result = {'status': 'ok', 'key': key, 'config': config, 'seed': seed, 'engine': 'functions',
              'metrics': out['metrics'], 'curve': [
                  {'iteration': h['iteration'], 'best': h['best_true'],
                   'estimate': -h['best_estimate'],
                   'evaluations_per_particle': h['evaluations'] / particles}
                  for h in out['history']]}
    return _publish(root, tmp, key, result)


def _publish(root: Path, tmp: Path, key: str, result: dict) -> dict:
    atomic_write_text(tmp / 'result.json', json.dumps(result, indent=2))
    final = root / key
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)                     # the run appears complete or not at all
    return result


def _finish(root: Path, tmp: Path, item: tuple[str, dict, dict, int], wall: float,
            engine: str) -> dict:
    from .run import _profile_dict
    from swarm_pso_node.learning.robot_profile import load_profile
    key, config, exp, seed = item
    summary_path = tmp / 'summary.json'
    if summary_path.is_file():                 # the ros engine's launcher wrote it
        summary = json.loads(summary_path.read_text())
    else:
        summary = collect(tmp, wall_time_s=wall,
                          profile=_profile_dict(load_profile(exp['arena']['profile'])))
    records = {f'robot_{k}': read_records(tmp / f'robot_{k}.jsonl') for k in range(exp['robots'])}
    result = {'status': 'ok', 'key': key, 'config': config, 'seed': seed, 'engine': engine,
              'metrics': metrics(summary, records), 'curve': [
                  {'iteration': r['iteration'], 'best': r['best'], 'mean': r['mean']}
                  for r in summary['fitness_per_iteration']],
              'robots_with_records': sum(1 for v in records.values() if v)}
    return _publish(root, tmp, key, result)


def _write_failure(root: Path, item: tuple[str, dict, dict, int], exc: Exception) -> dict:
    key, config, _exp, seed = item
    shutil.rmtree(root / f'.{key}.tmp', ignore_errors=True)
    message = ''.join(traceback.format_exception_only(type(exc), exc)).strip()
    result = {'status': 'failed', 'key': key, 'config': config, 'seed': seed, 'error': message}
    folder = root / key
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / 'result.json', json.dumps(result, indent=2))
    return result


def metrics(summary: dict[str, Any], records: dict[str, list[dict]] | None = None) -> dict[str, Any]:
    """The numbers a report compares, from a run's summary.json and robot records.

    Diversities are normalised by the first iteration's, as Pugh & Martinoli 2009 Sec.
    6.2 do (1: unchanged): ``early`` after a tenth of the iterations, ``final`` at the
    last. ``mean_neighbours``: neighbours per robot and iteration (Pugh 2006 Table 2).
    ``transfer_drop`` (runs with a transfer): the swarm's mean personal-best estimate just
    before the transfer minus its lowest over the 10 iterations after (Di Mario Fig. 12).
    """
    fe = summary['final_evaluation']
    fb = summary.get('final_evaluation_batch') or {}
    div = summary.get('diversity_per_iteration') or []
    diversity = {}
    for kind in ('euclidean', 'entropic'):
        first = div[0][kind] if div else 0.0
        for when, row in (('early', div[len(div) // 10] if div else None),
                          ('final', div[-1] if div else None)):
            diversity[f'diversity_{kind}_{when}'] = row[kind] / first if row and first > 0 else None
    iteration_records = [r for rs in (records or {}).values() for r in rs
                         if r.get('type') == 'iteration']
    counts = [len(r['neighbours']) for r in iteration_records if isinstance(r.get('neighbours'), list)]
    moved = [int(r['iteration']) for r in iteration_records if r.get('transferred')]
    curve = {row['iteration']: row['mean'] for row in summary['fitness_per_iteration']}
    drop = None
    if moved and min(moved) - 1 in curve:
        at = min(moved)
        drop = curve[at - 1] - min(curve[i] for i in range(at, at + 10) if i in curve)
    return {'final_mean': fe['mean'], 'final_std': fe['std'], 'final_runs': fe['runs'],
            'final_batch_mean': fb.get('mean'),
            'best_estimate': summary['in_run_best']['estimate'],       # Fan's Table 1 measure
            'selected_retest_mean': summary['selected'].get('retest_mean'),
            **diversity, 'mean_neighbours': float(sum(counts) / len(counts)) if counts else None,
            'transfer_drop': drop,
            'iterations': summary['iterations_completed'], 'evaluations': summary['evaluations'],
            'sim_time_s': summary['sim_time_s'], 'wall_time_s': summary['wall_time_s']}


# ---------------------------------------------------------------------- the sweep
def committed_runs(out: Path) -> dict[str, dict[str, Any]]:
    """The finished runs of DIR/RUNS_FILE by key: what a committed reproduction keeps of
    its runs (it has no run folders)."""
    path = out / RUNS_FILE
    if not path.is_file():
        return {}
    try:
        rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except ValueError:
        raise SpecError(f'{path}: not JSON lines') from None
    return {r['key']: r for r in rows if isinstance(r, dict) and r.get('status') == 'ok'
            and isinstance(r.get('key'), str)}


def pending(spec: dict[str, Any], out: Path, resume: bool
            ) -> tuple[list[Run], list[Run], list[Run], dict[str, dict[str, Any]]]:
    """(all runs, runs still to do, runs taken from DIR/RUNS_FILE, their rows there by
    key); without ``resume`` an existing sweep is an error."""
    runs = expand(spec)
    root = out / 'runs'
    if not resume and ((root.is_dir() and any(root.iterdir())) or (out / RUNS_FILE).is_file()):
        raise SpecError(f'{out} already holds a sweep; use --resume to continue it')
    for tmp in root.glob('.*.tmp') if root.is_dir() else []:
        if tmp.is_dir():                                  # half-written runs: redone
            shutil.rmtree(tmp, ignore_errors=True)
        else:                                             # half-received archives
            tmp.unlink(missing_ok=True)
    committed = committed_runs(out) if resume else {}
    todo, reused = [], []
    for run in runs:
        result = root / run.key / 'result.json'
        try:
            done = json.loads(result.read_text()).get('status') == 'ok'
        except (OSError, ValueError):
            done = False
        if not done:
            (reused if run.key in committed else todo).append(run)
    return runs, todo, reused, {r.key: committed[r.key] for r in reused}


#: Metrics a re-run need not repeat (everything else must, to the last digits).
CHECK_IGNORED = ('wall_time_s',)


def spot_checks(reused: list[Run]) -> list[Run]:
    """The runs re-run before a sweep grows on runs of RUNS_FILE: of each configuration
    its lowest seed (the code may have changed since they ran)."""
    first: dict[str, Run] = {}
    for run in sorted(reused, key=lambda r: r.seed):
        first.setdefault(run.label, run)
    return list(first.values())


def differences(fresh: dict[str, Any], committed: dict[str, Any]) -> list[str]:
    """The metrics of a re-run that differ from the committed run's (relative 1e-9)."""
    def same(a: Any, b: Any) -> bool:
        if isinstance(a, (int, float)) and isinstance(b, (int, float)):
            return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
        return a == b
    old = committed.get('metrics') or {}
    return [f'{k} {v!r} (committed {old.get(k)!r})' for k, v in (fresh.get('metrics') or {}).items()
            if k not in CHECK_IGNORED and not same(v, old.get(k))]


def chunks(spec: dict[str, Any], runs: list[Run], workers: int) -> list[list[Run]]:
    """Work units: batch-engine runs of one shape in groups (functions runs: in groups of
    ``chunk``, they take about a second each); the other engines one run each."""
    if spec['engine'] == 'functions':
        size = max(1, min(spec['chunk'], math.ceil(len(runs) / max(1, 4 * workers))))
        return [runs[i:i + size] for i in range(0, len(runs), size)]
    if spec['engine'] != 'batch':
        return [[r] for r in runs]
    by_shape: dict[tuple, list[Run]] = {}
    for r in runs:
        shape = (str(r.exp['arena']['profile']), r.exp['robots'], r.exp['arena']['control_period'])
        by_shape.setdefault(shape, []).append(r)
    out = []
    for group in by_shape.values():
        size = max(1, min(spec['chunk'], math.ceil(len(group) / max(1, workers))))
        out += [group[i:i + size] for i in range(0, len(group), size)]
    return out


def repo_relative(path: str) -> str:
    """A path under the repository as relative to it (sweep.json and the report are
    committed with the reproductions: no machine paths)."""
    try:
        return str(Path(path).resolve().relative_to(ROOT)) if path else path
    except ValueError:
        return path


def provenance(spec: dict[str, Any]) -> dict[str, Any]:
    spec = {**spec, **{k: repo_relative(spec[k]) for k in ('base', 'spec_file') if spec.get(k)}}
    version = project_version()
    try:
        dirty = bool(subprocess.run(['git', '-C', str(ROOT), 'status', '--porcelain'],
                                    capture_output=True, text=True, timeout=10).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        dirty = None
    return {'spec': spec, 'git_commit': version['commit'], 'git_dirty': dirty,
            'source': version['source'], 'python': version['python'],
            'packages': version['packages']}


def source_hash(root: Path = ROOT) -> str:
    """Hash of every file of ``SOURCE_PARTS`` (relative path and bytes; caches left
    out): equal on two nodes if and only if they run the same project code, committed
    or not."""
    h = hashlib.sha256()
    for part in SOURCE_PARTS:
        base = root / part
        files = [base] if base.is_file() else sorted(
            f for f in base.rglob('*') if f.is_file() and '__pycache__' not in f.parts
            and not f.name.endswith('.pyc') and '.egg-info' not in str(f.relative_to(root)))
        for f in files:
            h.update(str(f.relative_to(root)).encode() + b'\0' + f.read_bytes() + b'\0')
    return h.hexdigest()[:16]


_VERSION: dict[str, Any] | None = None


def project_version() -> dict[str, Any]:
    """This node's project version: git commit (None without git), source hash, Python
    and the versions of ``PACKAGES``; computed once per process."""
    global _VERSION
    if _VERSION is None:
        try:
            commit = subprocess.run(['git', '-C', str(ROOT), 'rev-parse', 'HEAD'],
                                    capture_output=True, text=True, timeout=10).stdout.strip() or None
        except (OSError, subprocess.SubprocessError):
            commit = None
        versions = {}
        for name in PACKAGES:
            try:
                versions[name] = importlib.metadata.version(name)
            except importlib.metadata.PackageNotFoundError:
                versions[name] = None
        _VERSION = {'commit': commit, 'source': source_hash(), 'python': sys.version.split()[0],
                    'packages': versions}
    return _VERSION


def version_mismatch(driver: dict[str, Any], node: dict[str, Any], where: str) -> str | None:
    """One line naming the node and both versions of what differs, or None if equal.
    A commit is compared only where both sides know theirs (a node may lack git)."""
    diffs = []
    if node['source'] != driver['source']:
        diffs.append(f"source {node['source']} (driver {driver['source']})")
    if node['commit'] and driver['commit'] and node['commit'] != driver['commit']:
        diffs.append(f"commit {node['commit'][:12]} (driver {driver['commit'][:12]})")
    if node['python'] != driver['python']:
        diffs.append(f"python {node['python']} (driver {driver['python']})")
    for name in sorted(set(driver['packages']) | set(node['packages'])):
        a, b = node['packages'].get(name), driver['packages'].get(name)
        if a != b:
            diffs.append(f'{name} {a} (driver {b})')
    if not diffs:
        return None
    return f'node {where} runs another project version: ' + ', '.join(diffs)


def sweep(spec: dict[str, Any], out: Path, *, workers: int, ray_address: str | None = None,
          use_ray: bool = False, resume: bool = False, progress: bool = True,
          log: Callable[[str], None] = print, command: str | None = None,
          store: str | None = None, max_retries: int = 3) -> dict[str, Any]:
    """Run what is left of a sweep; returns counts {'runs', 'done', 'failed', 'skipped',
    'retried'} (retried: task attempts repeated after a node or worker failure)."""
    out = Path(out)
    on_ray = bool(use_ray or ray_address)
    if store is not None and not on_ray:
        raise SpecError('--store needs --ray (a local sweep writes into --out directly)')
    store_dir = check_store_uri(store) if store is not None else None
    runs, todo, reused, committed = pending(spec, out, resume)
    out.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    try:                                # a resumed sweep's wall time adds up over invocations
        previous = json.loads((out / 'sweep.json').read_text())
        before = float(previous.get('wall_time_s', 0.0))
    except (OSError, ValueError, TypeError, AttributeError):
        previous, before = {}, 0.0
    meta = {**provenance(spec), 'workers': workers, 'ray': on_ray}
    # Runs kept from RUNS_FILE that other code ran are checked (spot_checks) and their
    # provenance kept; by this code (a grown sweep resumed again) they are not.
    same_code = previous.get('source') == meta['source']
    checks = spot_checks(reused) if not same_code else []
    if same_code and previous.get('checked_runs'):
        meta['checked_runs'] = previous['checked_runs']
    if reused or previous.get('earlier'):
        meta['earlier'] = previous.get('earlier', []) + (
            [] if same_code else [{k: previous.get(k) for k in ('git_commit', 'source',
                                                              'command', 'wall_time_s')}])
    if command:
        meta['command'] = command

    def save_meta() -> None:
        meta['wall_time_s'] = before + time.monotonic() - start
        atomic_write_text(out / 'sweep.json', json.dumps(meta, indent=2))
    save_meta()

    def work(these: list[Run], cpus: int) -> list[tuple]:     # chunks sized for `cpus`
        return [(spec['engine'], [(r.key, r.config, r.exp, r.seed) for r in unit], str(out))
                for unit in chunks(spec, these, cpus)]
    counts = {'runs': len(runs), 'done': 0, 'failed': 0, 'retried': 0, 'checked': len(checks),
              'skipped': len(runs) - len(todo) - len(checks)}
    bar = _progress(len(todo) + len(checks), progress, spec['name'])
    finished: list[dict] = []

    def account(results: list[dict]) -> None:
        finished.extend(results)
        for r in results:
            counts['done' if r['status'] == 'ok' else 'failed'] += 1
            if r['status'] != 'ok':
                log(f"run {r['key']} ({r['config']}, seed {r['seed']}) failed: {r['error']}")
        bar.update(len(results))
        bar.set_postfix(done=counts['done'], failed=counts['failed'])

    def verify_checks() -> None:
        # Runs of RUNS_FILE count as done only if the code still gives them: one per
        # configuration ran again first and must repeat every metric.
        for r in finished:
            diff = (differences(r, committed[r['key']]) if r['status'] == 'ok'
                    else [f"failed: {r['error']}"])
            if diff:
                raise SpecError(
                    f"run {r['key']} ({r['config']}, seed {r['seed']}) of {RUNS_FILE} does "
                    f"not repeat on this code: {'; '.join(diff[:3])}; run the sweep from "
                    'scratch (a new --out, without --resume)')
        meta['checked_runs'] = [r['key'] for r in finished]

    # Phases run in order on one executor (one Ray session): the checks, then the rest.
    phases = ([(checks, verify_checks)] if checks else []) + ([(todo, None)] if todo else [])
    if checks:
        log(f'sweep: {len(reused)} runs from {out / RUNS_FILE}; re-running {len(checks)} '
            'of them (one per configuration) to check that this code repeats them')
    try:
        if on_ray and phases:           # nothing left to run: no Ray session
            meta['transfer'] = _run_on_ray(work, phases, spec, ray_address, workers, account,
                                           counts, store_dir=store_dir, max_retries=max_retries)
            transfer = meta['transfer']
            if transfer['runs']:
                log(f"sweep: {transfer['runs']} run folders moved to the driver, "
                    f"{transfer['bytes'] / transfer['runs'] / 1024:.1f} kB per run compressed "
                    f"(largest {transfer['max_run_bytes'] / 1024:.1f} kB), "
                    f"{counts['retried']} task attempts retried")
        else:
            for these, after in phases:
                _run_on_pool(work(these, workers), workers, account)
                if after:
                    after()
    finally:
        bar.close()
        save_meta()
    return counts


def _progress(total: int, enabled: bool, name: str):
    from tqdm import tqdm
    return tqdm(total=total, desc=name, unit='run', disable=not enabled, dynamic_ncols=True)


def _run_on_pool(args: list[tuple], workers: int, account: Callable[[list[dict]], None]) -> None:
    if workers <= 1:
        for a in args:
            account(run_chunk(*a))
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    # fork: workers inherit the imported modules; the sweep runs no threads of its own.
    with ProcessPoolExecutor(max_workers=workers,
                             mp_context=multiprocessing.get_context('fork')) as pool:
        for future in as_completed([pool.submit(run_chunk, *a) for a in args]):
            account(future.result())


def task_cpus(engine: str, exp: dict[str, Any]) -> int:
    """CPUs one run of this engine keeps busy (a ros run: the bridge and every learner)."""
    return exp['robots'] + 1 if engine == 'ros' else 1


# ---------------------------------------------------------------------- Ray: the node side
def check_store_uri(store: str) -> Path:
    """``--store``: a folder that the driver and every node see (e.g. an NFS mount)."""
    if '://' in store and not store.startswith('file://'):
        raise SpecError(f'--store {store}: only a shared filesystem path (or file://) is '
                        'supported; object stores would need pyarrow, which this project '
                        'does not install')
    path = Path(store.removeprefix('file://')).expanduser().absolute()
    if not path.is_dir():
        raise SpecError(f'--store {store}: no such folder on the driver')
    return path


def node_name() -> str:
    try:
        import ray
        ip = ray.util.get_node_ip_address()
    except Exception:                                    # noqa: BLE001 (outside Ray)
        ip = '?'
    return f'{ip} ({socket.gethostname()})'


def check_version(driver: dict[str, Any]) -> None:
    """In a task: raise ClusterError if this node's project is not the driver's."""
    problem = version_mismatch(driver, project_version(), node_name())
    if problem:
        raise ClusterError(problem)


def _attempt() -> int:
    """This task's attempt (0 first, 1 after one retry); Ray exposes it only privately."""
    try:
        import ray
        return int(ray._private.worker.global_worker.core_worker.get_current_task_attempt_number())
    except Exception:                                    # noqa: BLE001 (not in a task)
        return 0


def probe_node(driver: dict[str, Any], store: str | None, token: str) -> str:
    """The start-up check on one node: its version, and that it can write the store."""
    check_version(driver)
    name = node_name()
    if store is not None:
        probe = Path(store) / f'.probe-{token}-{uuid.uuid4().hex[:8]}'
        try:
            atomic_write_text(probe, token)
        except OSError as exc:
            raise ClusterError(f'--store {Path(store).parent}: node {name} cannot write it '
                               f'({exc.strerror or exc})') from None
        return f'{name}\n{probe.name}'
    return name


def pack_run(folder: Path, archive: Path) -> tuple[int, str]:
    """A run folder as a tar.gz (its files relative to the folder); (size, sha256)."""
    with tarfile.open(archive, 'w:gz', compresslevel=6) as tar:
        for child in sorted(folder.iterdir()):
            tar.add(child, arcname=child.name)
    h = hashlib.sha256()
    with open(archive, 'rb') as f:
        for block in iter(lambda: f.read(1 << 20), b''):
            h.update(block)
    return archive.stat().st_size, h.hexdigest()


def remote_chunk(engine: str, items: list[tuple[str, dict, dict, int]], driver: dict[str, Any],
                 store: str | None):
    """A Ray generator task: check the version, run the chunk in a scratch folder of this
    node and yield, per run, a header (its result, archive size and hash) followed by the
    archive in pieces (or nothing more when it was written to the store); then 'end'.
    Every item carries the attempt, so the driver counts retries and never splices two
    attempts' archives (Ray replays a retried generator from its first item onwards and
    drops the items it already delivered)."""
    attempt = _attempt()
    check_version(driver)
    scratch = Path(tempfile.mkdtemp(prefix='sweep-'))
    try:
        for result in run_chunk(engine, items, str(scratch)):
            key = result['key']
            archive = scratch / f'{key}.tgz'
            size, sha = pack_run(scratch / 'runs' / key, archive)
            header = {'kind': 'run', 'key': key, 'attempt': attempt, 'result': result,
                      'size': size, 'sha256': sha, 'pieces': 0, 'stored': None}
            if store is not None:
                name = f'{key}.{sha[:12]}.tgz'
                tmp = Path(store) / f'.{name}.{uuid.uuid4().hex[:8]}'
                shutil.copyfile(archive, tmp)
                os.replace(tmp, Path(store) / name)
                yield {**header, 'stored': name}
            else:
                pieces = max(1, math.ceil(size / PIECE_BYTES))
                yield {**header, 'pieces': pieces}
                with open(archive, 'rb') as f:
                    for index in range(pieces):
                        yield {'kind': 'piece', 'key': key, 'attempt': attempt, 'index': index,
                               'data': f.read(PIECE_BYTES)}
            archive.unlink()
            shutil.rmtree(scratch / 'runs' / key, ignore_errors=True)
        yield {'kind': 'end', 'attempt': attempt}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


# ---------------------------------------------------------------------- Ray: the driver side
class Receiver:
    """One chunk's stream at the driver: writes each run's archive under a temporary
    name in DIR/runs, checks its size and hash, unpacks it and renames the folder into
    place. A run whose archive is incomplete, corrupt or made of two attempts' pieces,
    and every run the stream never delivered, is written and counted as failed."""

    def __init__(self, out: Path, items: list[tuple[str, dict, dict, int]],
                 store: Path | None, account: Callable[[list[dict]], None]):
        self.root = out / 'runs'
        self.root.mkdir(parents=True, exist_ok=True)
        self.items = {item[0]: item for item in items}
        self.store, self.account = store, account
        self.left = dict(self.items)           # runs not accounted yet
        self.current: dict[str, Any] | None = None
        self.file = None
        self.hash = None
        self.attempts = {0}
        self.bytes = 0
        self.sizes: list[int] = []

    def _part(self, key: str) -> Path:
        return self.root / f'.{key}.tgz.tmp'     # pending() removes leftovers

    def receive(self, item: dict[str, Any]) -> None:
        self.attempts.add(int(item.get('attempt', 0)))
        kind = item.get('kind')
        if kind == 'run':
            if self.current is not None:
                self._fail(self.current['key'], 'its archive stopped before its last piece')
            self._start(item)
        elif kind == 'piece':
            cur = self.current
            if cur is None or item['key'] != cur['key'] or item['index'] != cur['next']:
                key = item['key']
                if key in self.left and (cur is None or key != cur['key']):
                    self._fail(key, f"piece {item['index']} arrived without its header")
                return
            if item['attempt'] != cur['attempt']:
                cur['mixed'] = True                # a retry replaced the rest of the stream
            self.file.write(item['data'])
            self.hash.update(item['data'])
            cur['got'] += len(item['data'])
            cur['next'] += 1
            if cur['next'] == cur['pieces']:
                self._complete()
        elif kind == 'end':
            if self.current is not None:
                self._fail(self.current['key'], 'its archive stopped before its last piece')

    def _start(self, header: dict[str, Any]) -> None:
        key = header['key']
        if key not in self.left:                   # a replayed header of a run already here
            return
        self.current = {**header, 'next': 0, 'got': 0, 'mixed': False}
        if header['stored'] is not None:
            self._complete()
            return
        self.file = open(self._part(key), 'wb')
        self.hash = hashlib.sha256()

    def _complete(self) -> None:
        cur, self.current = self.current, None
        key = cur['key']
        try:
            if cur['stored'] is not None:
                archive = self.store / cur['stored']
                h = hashlib.sha256()
                with open(archive, 'rb') as f:
                    for block in iter(lambda: f.read(1 << 20), b''):
                        h.update(block)
                size, sha = archive.stat().st_size, h.hexdigest()
            else:
                self.file.close()
                archive, size, sha = self._part(key), cur['got'], self.hash.hexdigest()
            if cur['mixed']:
                raise ValueError('its pieces came from two attempts of a retried task')
            if size != cur['size'] or sha != cur['sha256']:
                raise ValueError(f"its archive arrived with {size} bytes, sha256 {sha[:12]} "
                                 f"(sent {cur['size']}, {cur['sha256'][:12]})")
            unpack_run(archive, self.root, key)
            if cur['stored'] is not None:
                archive.unlink(missing_ok=True)
        except (OSError, ValueError, tarfile.TarError) as exc:
            self._fail(key, str(exc))
            return
        finally:
            self._part(key).unlink(missing_ok=True)
        self.bytes += cur['size']
        self.sizes.append(cur['size'])
        del self.left[key]
        self.account([cur['result']])

    def _fail(self, key: str, why: str) -> None:
        if self.current is not None and self.current['key'] == key:
            self.current = None
            if self.file is not None:
                self.file.close()
        self._part(key).unlink(missing_ok=True)
        if key not in self.left:
            return
        item = self.left.pop(key)
        result = _write_failure(self.root, item, RuntimeError(
            f'the run\'s files did not reach the driver: {why}'))
        self.account([result])

    def close(self, why: str | None = None) -> None:
        """The stream ended (why: its error); every run still missing is failed."""
        for key in list(self.left):
            self._fail(key, why or 'the task ended without sending it')

    @property
    def retried(self) -> int:
        return max(self.attempts)


def unpack_run(archive: Path, root: Path, key: str) -> None:
    """Unpack a run's archive to root/.<key>.tmp and rename it to root/<key>."""
    tmp = _tmp_dir(root, key)
    try:
        with tarfile.open(archive, 'r:gz') as tar:
            tar.extractall(tmp, filter='data')     # no absolute paths, links out, devices
        if not (tmp / 'result.json').is_file():
            raise ValueError('its archive holds no result.json')
        final = root / key
        shutil.rmtree(final, ignore_errors=True)
        os.replace(tmp, final)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run_on_ray(work: Callable[[list[Run], int], list[tuple]],
                phases: list[tuple[list[Run], Callable[[], None] | None]], spec: dict[str, Any],
                address: str | None, workers: int,
                account: Callable[[list[dict]], None], counts: dict[str, int], *,
                store_dir: Path | None = None, max_retries: int = 3) -> dict[str, Any]:
    """Run the phases' runs in order in one Ray session (each phase's callback, if any,
    after its runs); returns what moved to the driver."""
    import ray
    # The tasks by their module's name: run as ``python -m`` this file is __main__, whose
    # functions Ray would pickle by value, with the driver's ROOT and caches in them.
    from swarm_bringup import sweep as mod
    started = not address
    if started:
        # A private local instance on the loopback interface, stopped at the end.
        ray.init(num_cpus=workers, include_dashboard=False, _node_ip_address='127.0.0.1',
                 log_to_driver=False, configure_logging=False)
    else:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    store_run = None
    cluster_cpus = workers
    receivers: list[Receiver] = []
    try:
        driver = project_version()
        if store_dir is not None:                  # this invocation's own folder in the store
            store_run = store_dir / f'sweep-{uuid.uuid4().hex[:12]}'
            store_run.mkdir()
        _probe_nodes(ray, driver, store_run)
        # Chunks sized for the cluster's CPUs (a local instance: --workers).
        cluster_cpus = int(ray.cluster_resources().get('CPU', 0)) or workers
        remote = ray.remote(mod.remote_chunk)
        for these, after in phases:
            _run_phase(ray, remote, work(these, cluster_cpus), spec, driver, store_run,
                       receivers, account, max_retries)
            if after:
                after()
    finally:
        counts['retried'] += sum(r.retried for r in receivers)
        if store_run is not None:
            shutil.rmtree(store_run, ignore_errors=True)
        ray.shutdown()
    sizes = [s for r in receivers for s in r.sizes]
    return {'runs': len(sizes), 'bytes': sum(sizes), 'max_run_bytes': max(sizes, default=0),
            'store': bool(store_dir), 'retried': counts['retried'], 'cluster_cpus': cluster_cpus}


def _run_phase(ray, remote, items_by_chunk: list[tuple], spec: dict[str, Any],
               driver: dict[str, Any], store_run: Path | None, receivers: list['Receiver'],
               account: Callable[[list[dict]], None], max_retries: int) -> None:
    """Submit the chunks and receive their runs as they finish."""
    gens = {}
    for engine, items, out in items_by_chunk:
        cpus = max(task_cpus(engine, exp) for _k, _c, exp, _s in items)
        gen = remote.options(num_cpus=cpus, max_retries=max_retries, retry_exceptions=False,
                             name=f"sweep:{spec['name']}").remote(
            engine, items, driver, str(store_run) if store_run else None)
        receivers.append(Receiver(Path(out), items, store_run, account))
        gens[gen] = receivers[-1]
    while gens:
        ready, _ = ray.wait(list(gens), num_returns=1)
        gen = ready[0]
        receiver = gens[gen]
        try:
            ref = next(gen)
        except StopIteration:
            receiver.close()
            del gens[gen]
            continue
        try:
            item = ray.get(ref)
        except ray.exceptions.RayError as exc:
            problem = _cluster_problem(exc)
            if problem:                        # another version: stop everything now
                for other in gens:
                    try:
                        ray.cancel(other, force=True)
                    except Exception:          # noqa: BLE001 (already finished)
                        pass
                raise ClusterError(problem) from None
            receiver.close(_one_line(exc))
            del gens[gen]
            continue
        del ref
        receiver.receive(item)


def _cluster_problem(exc: BaseException) -> str | None:
    """The one-line message of a ClusterError raised in a task (Ray wraps it)."""
    cause = getattr(exc, 'cause', None)
    if cause is not None and type(cause).__name__ == 'ClusterError':   # either module copy
        return str(cause)
    return None


def _one_line(exc: BaseException) -> str:
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    return f'{type(exc).__name__}: {lines[-1] if lines else ""}'


PROBE_TIMEOUT_S = 300.0


def _probe_nodes(ray, driver: dict[str, Any], store: Path | None) -> None:
    """Check every alive node with CPUs before any run: its version and the store."""
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy
    nodes = [n for n in ray.nodes() if n.get('Alive') and n.get('Resources', {}).get('CPU', 0) > 0]
    if not nodes:
        raise ClusterError('no node of the Ray cluster has CPUs (a head started with '
                           '--num-cpus 0 needs a worker: ray start --address HEAD:PORT)')
    token = uuid.uuid4().hex
    from swarm_bringup import sweep as mod
    probe = ray.remote(mod.probe_node)
    refs = [probe.options(num_cpus=0, max_retries=0, scheduling_strategy=NodeAffinitySchedulingStrategy(
        n['NodeID'], soft=False)).remote(driver, str(store) if store else None, token) for n in nodes]
    try:
        answers = ray.get(refs, timeout=PROBE_TIMEOUT_S)
    except ray.exceptions.GetTimeoutError:
        raise ClusterError(f'a node did not answer the start-up check within {PROBE_TIMEOUT_S:.0f} s') from None
    except ray.exceptions.RayError as exc:
        raise ClusterError(_cluster_problem(exc) or _one_line(exc)) from None
    for answer in answers:
        if store is None:
            continue
        name, probe_file = answer.split('\n')
        try:
            seen = (store / probe_file).read_text()
        except OSError:
            seen = None
        if seen != token:
            raise ClusterError(f'--store {store.parent}: the driver does not see what node {name} '
                               'wrote there (not a filesystem shared with the driver)')
        (store / probe_file).unlink()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='scripts/sweep', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('spec', help='sweep spec (YAML), e.g. experiments/fan2017.yaml')
    ap.add_argument('--out', required=True, help='sweep folder')
    ap.add_argument('--engine', choices=ENGINES, help='engine (default: the spec\'s, else batch)')
    ap.add_argument('--workers', type=int, default=os.cpu_count() or 1,
                    help='local processes (default: the number of cores); with --ray: the '
                         'local Ray instance\'s CPUs (on a cluster its CPUs size the chunks)')
    ap.add_argument('--ray', nargs='?', const='', default=None, metavar='ADDRESS',
                    help='run on Ray: a local instance, or the cluster at HOST:PORT '
                         '(default RAY_ADDRESS if set)')
    ap.add_argument('--store', metavar='PATH',
                    help='with --ray: send run folders through this folder, shared by the '
                         'driver and every node (default: through Ray\'s object store)')
    ap.add_argument('--max-retries', type=int, default=3,
                    help='with --ray: retries of a task lost to a node or worker failure '
                         '(default 3)')
    ap.add_argument('--resume', action='store_true', help='continue a sweep in --out')
    ap.add_argument('--seeds', type=int, help='number of seeds (overrides the spec)')
    ap.add_argument('--quick', action='store_true', help="the spec's quick settings (smoke size)")
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    args = ap.parse_args(argv)
    try:
        if args.workers < 1:
            raise SpecError('--workers must be >= 1')
        if args.max_retries < 0:
            raise SpecError('--max-retries must be >= 0')
        spec = load_spec(args.spec, seeds=args.seeds, quick=args.quick, engine=args.engine)
        use_ray = args.ray is not None
        address = (args.ray or os.environ.get('RAY_ADDRESS') or None) if use_ray else None
        counts = sweep(spec, Path(args.out), workers=args.workers, ray_address=address,
                       use_ray=use_ray, resume=args.resume, progress=not args.no_progress,
                       log=lambda m: print(m, file=sys.stderr), store=args.store,
                       max_retries=args.max_retries)
    except SpecError as exc:
        print(f'sweep: {exc}', file=sys.stderr)
        return 2
    checked = f" (of them {counts['checked']} re-run as a check)" if counts['checked'] else ''
    print(f"sweep {spec['name']}: {counts['runs']} runs, {counts['done']} done now{checked}, "
          f"{counts['skipped']} already done, {counts['failed']} failed, "
          f"{counts['retried']} retried -> {args.out}")
    return 1 if counts['failed'] else 0


if __name__ == '__main__':
    sys.exit(main())
