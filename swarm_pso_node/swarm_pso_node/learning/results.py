"""Run outputs (docs/architecture.md section 7), one file at a time: records,
checkpoints, the tables and plots of a summary, the best controller. The run folder as
a whole (its experiment.yaml, ``collect``) is ``run_folder``'s.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

# The one atomic write (atomic.py), under the names the tools import it by.
from .atomic import write_bytes as atomic_write_bytes
from .atomic import write_text as atomic_write_text


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(state))


class CheckpointError(ValueError):
    pass


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read a checkpoint; raise CheckpointError (not a traceback) if it is unusable."""
    try:
        state = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise CheckpointError(f'no checkpoint at {path}') from None
    except (OSError, ValueError) as exc:
        raise CheckpointError(f'corrupt checkpoint {path}: {exc}') from None
    if not isinstance(state, dict) or state.get('format') != 1 or 'agent' not in state:
        raise CheckpointError(f'corrupt checkpoint {path}: not a format-1 learner checkpoint')
    return state


class RecordWriter:
    """Append-only JSON lines, fsynced per record so a killed robot loses nothing written.

    Unbuffered: a failed write (full disk) leaves nothing pending that a later close
    would try again. A torn last line (killed mid-write, disk full) is ended first, so
    the next record starts on a line of its own; readers skip the torn one.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(self.path, 'ab', buffering=0)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        self._torn = False
        try:
            if not self.path.is_file():
                raise OSError('not a regular file')
            with open(self.path, 'rb') as f:
                f.seek(0, os.SEEK_END)
                if f.tell() > 0:
                    f.seek(-1, os.SEEK_END)
                    self._torn = f.read(1) != b'\n'
        except OSError:
            pass

    def write(self, record: dict[str, Any]) -> None:
        data = (json.dumps(record, default=jsonable) + '\n').encode()
        if self._torn:
            data = b'\n' + data
        try:
            view = memoryview(data)
            while view:
                n = self._f.write(view)
                self._torn = True
                view = view[n:]
            self._torn = False
            os.fsync(self._f.fileno())
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None

    def close(self) -> None:
        self._f.close()


def jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f'not JSON serialisable: {type(x).__name__}')


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Records of one robot; a torn last line (robot killed mid-write) is skipped."""
    out = []
    path = Path(path)
    if not path.is_file():
        return out            # absent, or not a regular file (e.g. a device): no records
    try:
        lines = path.read_text().splitlines()
    except FileNotFoundError:
        return out
    for line in lines:
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out


def records_complete(records: list[dict[str, Any]], iterations: int) -> bool:
    """A robot did its job: its iteration records run on without a gap or a repeat up
    to the run's last iteration (from 0, or from where a hand-over's checkpoints
    started), and its last record is the final test. What its processes' exit codes
    were does not matter: a learner restarted after a crash that finished is complete."""
    its = [int(r['iteration']) for r in records if r.get('type') == 'iteration']
    return (bool(its) and records[-1].get('type') == 'final'
            and its == list(range(its[0], its[0] + len(its))) and its[-1] + 1 >= iterations)


def iteration_table(records_by_robot: dict[str, list[dict]]) -> list[dict[str, Any]]:
    """Per iteration: mean and best of the robots' personal-best estimates.

    If a robot restarted, its latest record of an iteration wins.
    """
    per_iter: dict[int, dict[str, dict]] = {}
    for robot, records in records_by_robot.items():
        for r in records:
            if r.get('type') == 'iteration':
                per_iter.setdefault(int(r['iteration']), {})[robot] = r
    rows = []
    for it in sorted(per_iter):
        ests = [float(r['best_estimate']) for r in per_iter[it].values()
                if r.get('best_estimate') is not None and math.isfinite(r['best_estimate'])]
        pbests = [float(p['pbest_mean']) for r in per_iter[it].values()
                  for p in r.get('particles', []) if p.get('pbest_mean') is not None]
        rows.append({'iteration': it, 'robots': len(per_iter[it]),
                     'best': max(ests) if ests else float('nan'),
                     'mean': float(np.mean(pbests)) if pbests else
                     (float(np.mean(ests)) if ests else float('nan')),
                     # the spread of the swarm's personal bests (fitness.png's band)
                     'p25': float(np.percentile(pbests or ests, 25)) if pbests or ests
                     else float('nan'),
                     'p75': float(np.percentile(pbests or ests, 75)) if pbests or ests
                     else float('nan'),
                     'sim_time': max(float(r.get('sim_time', 0.0)) for r in per_iter[it].values())})
    return rows


def diversity_table(records_by_robot: dict[str, list[dict]]) -> list[dict[str, Any]]:
    """Per iteration: the swarm's personal-best diversity, from the record that saw most.

    Every robot computes it from the bests on /swarm/pbest (``swarm_diversity`` of its
    records); the one that heard most personal bests counts (ties: the first robot).
    """
    per_iter: dict[int, tuple] = {}
    for robot, records in sorted(records_by_robot.items(), key=lambda kv: _robot_key(kv[0])):
        for r in records:
            d = r.get('swarm_diversity') if r.get('type') == 'iteration' else None
            if d is None:
                continue
            it = int(r['iteration'])
            if it not in per_iter or d['pbests'] > per_iter[it][1]['pbests']:
                per_iter[it] = (robot, d)
    return [{'iteration': it, 'euclidean': d['euclidean'], 'entropic': d['entropic'],
             'pbests': d['pbests'], 'robot': robot}
            for it, (robot, d) in sorted(per_iter.items())]


def _robot_key(name: str) -> int:
    tail = name.rsplit('_', 1)[-1]
    return int(tail) if tail.isdigit() else 0


def plot_diversity(rows: list[dict[str, Any]], path: str | Path, title: str) -> None:
    """Euclidean and entropic diversity of the personal bests (like Pugh 2009 Fig. 8)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.6), dpi=100)
    its = [r['iteration'] + 1 for r in rows]
    for ax, key, label in zip(axes, ('euclidean', 'entropic'),
                              ('Euclidean diversity', 'entropic diversity (social entropy)')):
        ax.plot(its, [r[key] for r in rows])
        ax.set_xlabel('iteration')
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel(label)
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def mean_ci95(samples: list[float]) -> tuple[float, float, int]:
    """(mean, half-width of the 95 % t confidence interval of the mean, n); the half-width
    is nan for fewer than 2 samples."""
    xs = [float(x) for x in samples if x is not None and math.isfinite(x)]
    if not xs:
        return float('nan'), float('nan'), 0
    if len(xs) < 2:
        return xs[0], float('nan'), 1
    from scipy import stats
    half = float(stats.t.ppf(0.975, len(xs) - 1) * np.std(xs, ddof=1) / math.sqrt(len(xs)))
    return float(np.mean(xs)), half, len(xs)


def fitness_marks(finals: list[dict[str, Any]], selected: dict[str, Any],
                  baseline: list[float] | None = None) -> list[dict[str, Any]]:
    """The end-of-run points of fitness.png, each {'label', 'mean', 'ci', 'n'}: the re-test
    of the chosen candidate (its re-test samples, claimant's left out as in the choice),
    the final test of the selected controller, and a random-controller baseline (samples)
    if the run has one."""
    marks = []
    # The choice's row of the pool (every robot's final record holds the same table).
    chooser = next((f for f in finals if f.get('pool_index') is not None
                    and f.get('best_position') == selected.get('position')), None)
    if chooser is not None and chooser['pool_index'] < len(chooser.get('pool') or []):
        idx = chooser['pool_index']
        by = set(chooser['pool'][idx].get('retest_by') or [])
        re = [s for f in finals if str(f['robot']) in by
              for s in (f.get('pool_samples') or {}).get(str(idx), [])]
        if re:
            m, ci, n = mean_ci95(re)
            marks.append({'label': 're-test of the choice', 'mean': m, 'ci': ci, 'n': n})
    # The selected controller's final test only (robots that disagreed tested others).
    final = [s for f in sorted(finals, key=lambda r: str(r['robot']))
             if selected.get('position') is None or f.get('best_position') == selected['position']
             for s in f.get('samples', [])]
    if final:
        m, ci, n = mean_ci95(final)
        marks.append({'label': 'final test', 'mean': m, 'ci': ci, 'n': n})
    if baseline:
        m, ci, n = mean_ci95(baseline)
        marks.append({'label': 'random controller', 'mean': m, 'ci': ci, 'n': n})
    return marks


def plot_fitness(rows: list[dict[str, Any]], path: str | Path, title: str,
                 marks: list[dict[str, Any]] | None = None) -> None:
    """Write ``fitness_figure`` as a PNG (atomically)."""
    import io

    fig = fitness_figure(rows, title, marks)       # chooses the Agg backend first
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def fitness_figure(rows: list[dict[str, Any]], title: str,
                   marks: list[dict[str, Any]] | None = None) -> Any:
    """Swarm fitness per iteration (like Di Mario Fig. 12) and, on a second panel with the
    same y scale, the end of the run: re-test choice, final test and baseline with their
    95 % CIs (``fitness_marks``), so the noisy in-run curve does not read as the result."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator
    marks = marks or []
    fig, (ax, axm) = plt.subplots(1, 2, figsize=(8.4, 4.2), dpi=100, sharey=True,
                                  gridspec_kw={'width_ratios': [3, 1.4]})
    its = [r['iteration'] + 1 for r in rows]
    if rows and all('p25' in r for r in rows):
        ax.fill_between(its, [r['p25'] for r in rows], [r['p75'] for r in rows], alpha=0.25,
                        color='C0', lw=0, label='personal bests, 25-75 %')
    ax.plot(its, [r['mean'] for r in rows], color='C0', label='mean of personal-best estimates')
    ax.plot(its, [r['best'] for r in rows], color='C1', label='best personal-best estimate')
    ax.set_xlabel('iteration')
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel('fitness F (higher is better)')
    ax.set_title('during learning (noisy estimates)', fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc='lower right', fontsize=8)
    colours = {'re-test of the choice': 'C2', 'final test': 'C3', 'random controller': 'C7'}
    for i, m in enumerate(marks):
        ci = m['ci'] if math.isfinite(m['ci']) else 0.0
        axm.errorbar([i], [m['mean']], yerr=[ci], fmt='o', capsize=5,
                     color=colours.get(m['label'], 'k'))
    axm.set_xticks(range(len(marks)))
    axm.set_xticklabels([f"{m['label']}\n(n = {m['n']})".replace(' of the', '\nof the')
                         for m in marks], fontsize=8)
    axm.set_xlim(-0.6, max(len(marks), 1) - 0.4)
    axm.set_title('end of run: mean, 95 % CI', fontsize=9)
    axm.grid(alpha=0.3, axis='y')
    if not marks:
        axm.text(0.5, 0.5, 'no final test\nrecorded', transform=axm.transAxes, ha='center',
                 va='center', fontsize=8)
    ax.set_ylim(bottom=0.0)          # after the marks: one scale for both panels
    fig.suptitle(f'Swarm fitness: {title}, {len(rows)} iterations', fontsize=10)
    fig.tight_layout()
    return fig


def write_controller(path: str | Path, weights: list[float], estimate: float,
                     profile_name: str, profile: dict[str, Any] | None = None,
                     kind: str = 'recurrent') -> None:
    doc = {'format': 1, 'profile': profile_name, 'controller': kind,
           'weights': [float(w) for w in weights], 'fitness_estimate': float(estimate)}
    if profile is not None:
        doc['profile_data'] = profile
    atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False))


def load_controller(path: str | Path, dim: int | None = None) -> tuple[list[float], str]:
    """Weights and profile name of a best_controller.yaml; ValueError if unusable."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'cannot read controller {path}: {exc}') from None
    if not isinstance(doc, dict) or not isinstance(doc.get('weights'), list):
        raise ValueError(f'{path}: not a controller file (no weights list)')
    weights = [float(w) for w in doc['weights']]
    if not all(math.isfinite(w) for w in weights):
        raise ValueError(f'{path}: non-finite weights')
    if dim is not None and len(weights) != dim:
        raise ValueError(f'{path}: {len(weights)} weights, the profile needs {dim}')
    return weights, str(doc.get('profile', ''))


def controller_kind(path: str | Path) -> str:
    """The ``controller`` kind of a best_controller.yaml (files before it: recurrent)."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'cannot read controller {path}: {exc}') from None
    kind = doc.get('controller', 'recurrent') if isinstance(doc, dict) else 'recurrent'
    return str(kind)
