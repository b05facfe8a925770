"""A run folder's files as a whole: its experiment.yaml (written once at the start, read
back by every later step) and its summary (``collect``, from the robots' records).

Layout of a run folder::

    experiment.yaml            the resolved configuration plus its derived sizes
    robot_<k>.jsonl            one record per robot per iteration, then a 'final' record
    checkpoints/robot_<k>.json written atomically after every iteration
    summary.json, fitness.png, diversity.png, best_controller.yaml   written by ``collect``

It sits above ``experiment`` (the door that validates what it reads) and ``results``
(the single files: records, checkpoints, plots, the controller file).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from . import experiment, final_choice, results
from .atomic import write_text
from .learner import LearnerConfig
from .robot_profile import load_profile

RUN_FILE = 'experiment.yaml'        # a run folder's experiment: resolved keys + derived sizes
DERIVED = ('dimension', 'particles')     # the keys of derived_sizes, not read back


def derived_sizes(exp: dict[str, Any]) -> tuple[LearnerConfig, dict[str, int]]:
    """Robot 0's LearnerConfig, the one owner of the sizes derived from an experiment, and
    those sizes as reports show them (controller dimension, particles in total)."""
    cfg = experiment.learner_config(exp, 0, load_profile(exp['arena']['profile']).n_sensors)
    return cfg, {'dimension': cfg.dimension, 'particles': cfg.optimiser.particles_total}


def write_run(exp: dict[str, Any], folder: str | Path) -> LearnerConfig:
    """Write ``folder/experiment.yaml``: the resolved experiment plus its derived sizes.
    Returns robot 0's LearnerConfig."""
    cfg, sizes = derived_sizes(exp)
    doc = dict(exp, **sizes)
    Path(folder).mkdir(parents=True, exist_ok=True)
    write_text(Path(folder) / RUN_FILE, yaml.safe_dump(doc, sort_keys=False))
    return cfg


def read_run(folder: str | Path) -> dict[str, Any]:
    """The validated experiment of a run folder (``write_run``); ValueError in one line
    when the folder has none or it does not parse."""
    path = Path(folder) / RUN_FILE
    if not path.is_file():
        raise ValueError(f'{folder}: no {RUN_FILE} there (not a run folder)')
    try:
        exp = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read: {exc}') from None
    if not isinstance(exp, dict):
        raise ValueError(f'{path}: expected a mapping at the top level')
    return experiment.validate({k: v for k, v in exp.items() if k not in DERIVED})


def collect(out_dir: str | Path, *, robots_failed: Iterable[str] = (),
            wall_time_s: float = float('nan'), profile: dict[str, Any] | None = None,
            extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write summary.json, fitness.png and best_controller.yaml from the records."""
    out = Path(out_dir)
    exp = read_run(out)
    sizes = derived_sizes(exp)[1]
    n = int(exp['robots'])
    records = {f'robot_{k}': results.read_records(out / f'robot_{k}.jsonl') for k in range(n)}
    rows = results.iteration_table(records)
    diversity = results.diversity_table(records)
    # A resumed run may hold an older final test of a robot too: its last one counts.
    finals = [[r for r in recs if r.get('type') == 'final'][-1] for recs in records.values()
              if any(r.get('type') == 'final' for r in recs)]
    iterations = [r for recs in records.values() for r in recs if r.get('type') == 'iteration']
    selected, in_run_best = final_choice.selection(finals, iterations, exp)
    best_pos = selected['position']
    # Only the robots that tested the selected controller: should the robots disagree on
    # the choice (faults), each choice's samples are reported apart, never averaged.
    choices = final_choice.final_choices(finals, best_pos)
    testers = [f for f in sorted(finals, key=lambda r: r['robot'])
               if best_pos is not None and list(f['best_position']) == list(best_pos)]
    samples = [s for f in testers for s in f['samples']]
    # The batch engine also records its own final test beside the reference physics'.
    batch_samples = [s for f in testers for s in f.get('batch_samples', [])]
    if exp['world'] == 'hardware':
        # Readings are stamped with the wall clock (no /clock), so a record's sim_time is
        # an epoch time: the robot time of the run is the steps its bridges counted, one
        # control period each (in simulation the two are the same number).
        sim_time = max([int(r.get('step', 0)) for recs in records.values() for r in recs],
                       default=0) * float(exp['arena']['control_period'])
    else:
        sim_time = max([float(r.get('sim_time', 0.0)) for recs in records.values()
                        for r in recs], default=0.0)
    summary = {
        'robots': n,
        'algorithm': exp['optimiser']['algorithm'],
        'seed': exp['seed'],
        'dimension': sizes['dimension'],
        'particles': sizes['particles'],
        'iterations_completed': (max(r['iteration'] for r in rows) + 1) if rows else 0,
        'evaluations': sum(max([r.get('evaluations', 0) for r in recs
                                if r.get('type') == 'iteration'], default=0)
                           for recs in records.values()),
        'best_position': best_pos,            # the controller of the final test (= selected)
        'in_run_best': in_run_best,
        'selected': selected,
        'final_evaluation': {
            'of': 'selected',
            'runs': len(samples),
            'eval_s': exp['learning']['final_eval_s'],
            'mean': float(np.mean(samples)) if samples else None,
            'std': float(np.std(samples, ddof=1)) if len(samples) > 1 else None,
            # False: the robots tested different controllers; mean and std are of the
            # selected one's testers, 'choices' has each controller's own samples.
            'agreed': len(choices) <= 1,
            'robots': [str(f['robot']) for f in testers],
        },
        'engine': 'batch' if any(r.get('engine') == 'batch' for r in iterations) else None,
        'sim_time_s': sim_time,
        'wall_time_s': wall_time_s,
        'real_time_factor': sim_time / wall_time_s if wall_time_s and wall_time_s > 0 else None,
        'robots_failed': sorted(robots_failed),
        # Learners that resumed from their checkpoint (one 'resume' record each).
        'restarts': [{k: r.get(k) for k in ('robot', 'epoch', 'iteration', 'wall_time')}
                     for recs in records.values() for r in recs if r.get('type') == 'resume'],
        # Rejected / superseded inputs per robot, as of its last record.
        'rejections': {robot: [r for r in recs if 'rejections' in r][-1]['rejections']
                       for robot, recs in records.items() if any('rejections' in r for r in recs)},
        **(extra or {}),
        'fitness_per_iteration': rows,
        'diversity_per_iteration': diversity,     # of the swarm's personal bests
        'config': exp,
    }
    if len(choices) > 1:
        summary['final_evaluation']['choices'] = choices
    if batch_samples:
        summary['final_evaluation']['physics'] = finals[0].get('physics', 'pybullet')
        summary['final_evaluation_batch'] = {
            'runs': len(batch_samples), 'eval_s': exp['learning']['final_eval_s'],
            'mean': float(np.mean(batch_samples)),
            'std': float(np.std(batch_samples, ddof=1)) if len(batch_samples) > 1 else None}
    if summary['engine'] is None:
        del summary['engine']
    write_text(out / 'summary.json', json.dumps(summary, indent=2, default=results.jsonable))
    title = f"{exp['optimiser']['algorithm']}, {n} robots, seed {exp['seed']}"
    if rows:
        baseline = ((extra or {}).get('baselines') or {}).get('random_weights')
        results.plot_fitness(rows, out / 'fitness.png', title,
                             results.fitness_marks(finals, selected, baseline))
    if diversity:
        results.plot_diversity(diversity, out / 'diversity.png', title)
    if best_pos is not None:
        results.write_controller(out / 'best_controller.yaml', best_pos, selected['estimate'],
                         exp['arena']['profile'], profile,
                         (exp.get('controller') or {}).get('kind', 'recurrent'))
    return summary
