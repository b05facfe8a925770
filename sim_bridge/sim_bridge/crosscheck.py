"""Cross-validation of the batch engine against the PyBullet arena (the reference).

The same controllers, arena settings and seeds in both engines, tested like the final
test (every robot of the arena runs the controller: pose randomisation, then an
evaluation), and compared:

* controller classes: a Braitenberg-style obstacle avoider (aggregation task: a robot
  that turns towards the centre of mass of the robots it senses), driving straight,
  20 random weight vectors (uniform in the optimiser's initial range) and a controller
  learned in PyBullet (``--learned best_controller.yaml``, or one learned here by the
  in-process runner); per class the mean fitness per engine, the difference with its
  95 % confidence interval (Welch) and Welch's t-test and Mann-Whitney U p-values;
  the Spearman rank correlation of the 20 random controllers' means;
* transfer: controllers learned in the batch engine (``--transfer-seeds`` runs of the
  experiment) re-tested in PyBullet; the share of their batch-engine final fitness
  they keep.

    python -m sim_bridge.crosscheck [--config configs/dimario_table2.yaml] [--runs 100]
        [--learned FILE] [--transfer-seeds 10] [--substeps 2] [--json FILE] [--quick]
    python -m sim_bridge.crosscheck --config configs/pugh2006_aggregation.yaml --quick

Targets (issue 8): |difference| <= 0.03 for every class, Spearman >= 0.9, transfer >= 90 %.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.controller import controller_dimension
from swarm_pso_node.learning.results import load_controller
from swarm_pso_node.learning.robot_profile import load_profile

from .analyse import final_test, straight_weights
from .batch.runner import BATCH_SUBSTEPS, evaluate_controllers, run_batch
from .inprocess import arena_config, run_in_process

ROOT = Path(__file__).resolve().parents[2]
TARGET_DIFF, TARGET_SPEARMAN, TARGET_TRANSFER = 0.03, 0.9, 0.9


def avoider_weights(bearings: np.ndarray) -> np.ndarray:
    """A Braitenberg-style avoider in the recurrent net's weight layout.

    Forward bias on both wheels; an obstacle on one side speeds up that side's wheel
    and slows the other (turn away); one in front slows the right wheel more (turn right).
    """
    s = len(bearings)
    side, front = np.sin(bearings), np.maximum(np.cos(bearings), 0.0)
    w = np.zeros(2 * (s + 3))
    w[:s] = 6.0 * side + 4.0 * front            # left neuron
    w[s] = 2.0
    w[s + 3:2 * s + 3] = -6.0 * side - 8.0 * front
    w[2 * s + 3] = 2.0
    return w


def aggregator_weights(n_sensors: int) -> np.ndarray:
    """Aggregation net: forward bias on both wheels, and the centre of mass to the left
    (its y input) slows the left wheel and speeds up the right one (turn towards it)."""
    s = n_sensors + 2                            # inputs: sensors, x, y
    w = np.zeros(controller_dimension(n_sensors, 'aggregation'))
    w[s] = w[(s + 3) + s] = 3.0                  # biases
    w[s - 1], w[(s + 3) + s - 1] = -40.0, 40.0   # y
    return w


def compare(batch: list[float], reference: list[float]) -> dict[str, float]:
    b, r = np.asarray(batch), np.asarray(reference)
    diff = b.mean() - r.mean()
    se = math.sqrt(b.var(ddof=1) / b.size + r.var(ddof=1) / r.size)
    welch = stats.ttest_ind(b, r, equal_var=False)
    dof = float(welch.df) if hasattr(welch, 'df') else b.size + r.size - 2
    half = float(stats.t.ppf(0.975, dof)) * se if se > 0 else 0.0
    mwu = stats.mannwhitneyu(b, r) if se > 0 else None
    return {'batch': float(b.mean()), 'pybullet': float(r.mean()), 'diff': float(diff),
            'ci_low': float(diff - half), 'ci_high': float(diff + half),
            'welch_p': float(welch.pvalue) if se > 0 else 1.0,
            'mwu_p': float(mwu.pvalue) if mwu is not None else 1.0, 'n': int(b.size)}


def pybullet_samples(exp: dict[str, Any], weights: np.ndarray, runs: int) -> list[float]:
    learn = exp['learning']
    return [float(x) for x in final_test(lambda _run, _rng: weights, config=arena_config(exp),
                                         runs=runs, eval_s=learn['final_eval_s'],
                                         randomise_s=learn['randomise_s'], seed=exp['seed'],
                                         fitness_sensing=learn['fitness_sensing'],
                                         kind=exp['controller']['kind'], task=learn['task'])]


def learned_in_pybullet(exp: dict[str, Any]) -> np.ndarray:
    with tempfile.TemporaryDirectory() as tmp:
        learners = run_in_process(dict(exp, learning=dict(exp['learning'], final_runs=0)), tmp)
    return np.asarray(learners[0].swarm_best()[0])


def crosscheck(exp: dict[str, Any], runs: int, learned: np.ndarray | None,
               transfer_seeds: int, n_random: int = 20, substeps: int = BATCH_SUBSTEPS,
               log=print) -> dict[str, Any]:
    profile = load_profile(exp['arena']['profile'])
    bearings = np.asarray(profile.ir_bearings)
    o = exp['optimiser']
    kind = exp['controller']['kind']
    rng = np.random.default_rng(20260)
    controllers = ({'aggregator': aggregator_weights(profile.n_sensors)} if kind == 'aggregation'
                   else {'avoider': avoider_weights(bearings)} if kind == 'recurrent' else {})
    controllers['straight'] = straight_weights(profile.n_sensors, kind)
    randoms = [rng.uniform(o['init_low'], o['init_high'], controller_dimension(profile.n_sensors, kind))
               for _ in range(n_random)]
    if learned is None:
        log('learning a controller in PyBullet (in-process runner) ...')
        learned = learned_in_pybullet(exp)
    controllers['learned in PyBullet'] = learned
    names = list(controllers) + [f'random {i}' for i in range(n_random)]
    weights = list(controllers.values()) + randoms
    t0 = time.perf_counter()
    batch = evaluate_controllers(exp, weights, runs, substeps=substeps)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    reference = []
    for i, w in enumerate(weights):
        reference.append(pybullet_samples(exp, w, runs))
        log(f'  pybullet {i + 1}/{len(weights)}', end='\r')
    log('')
    t_ref = time.perf_counter() - t0
    rows = {name: compare(b, r) for name, b, r in zip(names, batch, reference)}
    random_rows = [rows[f'random {i}'] for i in range(n_random)]
    fixed = len(controllers)
    pooled = compare([x for b in batch[fixed:] for x in b], [x for r in reference[fixed:] for x in r])
    spearman = stats.spearmanr([r['batch'] for r in random_rows],
                               [r['pybullet'] for r in random_rows])
    classes = {k: rows[k] for k in controllers}
    classes['random (20, pooled)'] = pooled
    result: dict[str, Any] = {
        'config': exp.get('name'), 'runs_per_controller': runs, 'substeps': substeps,
        'classes': classes,
        'random': random_rows, 'spearman_random': float(spearman.statistic),
        'spearman_p': float(spearman.pvalue), 'wall_s': {'batch': t_batch, 'pybullet': t_ref}}
    if transfer_seeds:
        log(f'learning {transfer_seeds} runs in the batch engine, testing them in PyBullet ...')
        t0 = time.perf_counter()
        res = run_batch([(exp, seed) for seed in range(1, transfer_seeds + 1)], substeps=substeps)
        kept = [float(np.mean(r.final_samples) / np.mean(r.final_samples_batch)) for r in res]
        result['transfer'] = {
            'seeds': transfer_seeds, 'wall_s': time.perf_counter() - t0,
            'batch_final': [float(np.mean(r.final_samples_batch)) for r in res],
            'pybullet_final': [float(np.mean(r.final_samples)) for r in res],
            'kept': kept, 'kept_mean': float(np.mean(kept)),
            'kept_of_means': float(np.mean([np.mean(r.final_samples) for r in res])
                                   / np.mean([np.mean(r.final_samples_batch) for r in res]))}
    result['verdict'] = {
        'diff_within_target': all(abs(r['diff']) <= TARGET_DIFF for r in classes.values()),
        'spearman_within_target': result['spearman_random'] >= TARGET_SPEARMAN,
        'transfer_within_target': (result['transfer']['kept_of_means'] >= TARGET_TRANSFER
                                   if 'transfer' in result else None)}
    return result


def table(result: dict[str, Any]) -> str:
    lines = ['| controller | batch | PyBullet | difference [95 % CI] | Welch p | Mann-Whitney p |',
             '|---|---|---|---|---|---|']
    for name, r in result['classes'].items():
        lines.append(f"| {name} | {r['batch']:.3f} | {r['pybullet']:.3f} | {r['diff']:+.3f} "
                     f"[{r['ci_low']:+.3f}, {r['ci_high']:+.3f}] | {r['welch_p']:.2g} | "
                     f"{r['mwu_p']:.2g} |")
    lines.append('')
    lines.append(f"Spearman rank correlation of the 20 random controllers' means: "
                 f"{result['spearman_random']:.3f} (p = {result['spearman_p']:.2g})")
    if 'transfer' in result:
        t = result['transfer']
        lines.append(f"Transfer: {t['seeds']} runs learned in the batch engine keep "
                     f"{100 * t['kept_of_means']:.1f} % of their batch-engine final fitness in "
                     f"PyBullet (mean {np.mean(t['pybullet_final']):.3f} vs "
                     f"{np.mean(t['batch_final']):.3f}; per run {min(t['kept']) * 100:.0f}-"
                     f"{max(t['kept']) * 100:.0f} %)")
    v = result['verdict']
    lines.append(f"Targets: |difference| <= {TARGET_DIFF}: {v['diff_within_target']}; "
                 f"Spearman >= {TARGET_SPEARMAN}: {v['spearman_within_target']}; "
                 f"transfer >= {TARGET_TRANSFER:.0%}: {v['transfer_within_target']}")
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='python -m sim_bridge.crosscheck', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--config', default=str(ROOT / 'configs' / 'dimario_table2.yaml'))
    ap.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    ap.add_argument('--runs', type=int, default=100, help='evaluations per controller and engine')
    ap.add_argument('--learned', help='best_controller.yaml learned in PyBullet (default: learn one)')
    ap.add_argument('--transfer-seeds', type=int, default=10)
    ap.add_argument('--quick', action='store_true', help='20 runs, 3 transfer seeds of 5 iterations')
    ap.add_argument('--substeps', type=int, default=BATCH_SUBSTEPS,
                    help=f'batch engine motion substeps per control period (default {BATCH_SUBSTEPS})')
    ap.add_argument('--json', help='write the full result here')
    args = ap.parse_args(argv)
    try:
        sets = list(args.set)
        if args.quick:
            args.runs, args.transfer_seeds = 20, 3
            sets.append('learning.iterations=5')
        exp = experiment.load(args.config, sets)
        learned = None
        if args.learned:
            profile = load_profile(exp['arena']['profile'])
            dim = controller_dimension(profile.n_sensors, exp['controller']['kind'])
            learned = np.asarray(load_controller(args.learned, dim)[0])
    except ValueError as exc:
        print(f'crosscheck: {exc}', file=sys.stderr)
        return 2
    result = crosscheck(exp, args.runs, learned, args.transfer_seeds, substeps=args.substeps,
                        log=lambda *a, **k: print(*a, **k, file=sys.stderr, flush=True))
    print(table(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
