#!/usr/bin/env python3
"""Noise-resistance benchmark: pso vs pso_nr vs pso_rep vs pso_ocba at equal evaluation budget.

Normalised noisy benchmarks of the lecture (W11): f(x) / max f + N(0, sigma) or
+ A * Bernoulli(p), minimised (the optimisers maximise the negated value). Every
algorithm gets the same number of evaluations per particle (``--budget``):
iterations = budget // (evaluations per particle per iteration: pso 1, pso_nr
1 + reevaluations, pso_rep rep_k, pso_ocba ocba_budget). Reported per cell: the
median over seeds of the true (noise-free) value of the final best, i.e. of the
solution the algorithm would return (its personal best of highest estimated
fitness; lower is better), the iterations run, and in the JSON also the
over-estimation (true - estimated value of that best) and every seed's value.

Optimiser defaults follow Di Mario Table I (benchmark column) and the lecture's
PSO-pbest slide: D = 24, Np = 24 on 4 robots, ring of particles, w = 0.6,
pw = nw = 2, Vmax = 5.12, positions in [-5.12, 5.12]; pso_nr re-evaluates the
personal best once per iteration (2 evaluations per particle per iteration),
pso_rep averages 3, pso_ocba uses n0 = 2, Delta = 2, 4 evaluations per particle
per iteration (the lecture's 10 / 4 with --ocba-budget 10 --ocba-delta 4).

Prints a table and writes bench_noise.json and bench_noise.png (medians with
inter-quartile bars, one panel per function) to --out.

    # quick check (D = 5, about 10 s)
    python scripts/bench_noise.py --quick --out /tmp/bench_noise_quick
    # the reference run reported in tests/unit/test_noise_resistance.py (about 4 min)
    python scripts/bench_noise.py --out /tmp/bench_noise --seeds 6 --budget 500
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from swarm_pso_node.learning import experiment
from swarm_pso_node.learning.swarm_driver import run_benchmark

ALGS = ('pso', 'pso_nr', 'pso_rep', 'pso_ocba')


def run_case(alg: str, func: str, dim: int, noise: dict, seeds: int, budget: int,
             robots: int, optimiser: dict, seed0: int = 0) -> dict:
    """The functions engine's runs (swarm_driver.run_benchmark) of one cell, summarised."""
    exp = experiment.validate({'robots': robots, 'optimiser': dict(optimiser, algorithm=alg),
                               'benchmark': {'function': func, 'dim': dim, 'budget': budget,
                                             **noise}})
    runs = [run_benchmark({**exp, 'seed': s})['metrics'] for s in range(seed0, seed0 + seeds)]
    trues = [m['true_value'] for m in runs]
    q1, q3 = np.percentile(trues, [25, 75])
    return {'median_true': float(np.median(trues)), 'q1_true': float(q1), 'q3_true': float(q3),
            'median_overestimation': float(np.median([m['overestimation'] for m in runs])),
            'iterations': runs[0]['iterations'],
            'evaluations': int(np.median([m['evaluations'] for m in runs])), 'true': trues}


def noise_cases(sigmas: list[float], amplitude: float, p: float) -> list[tuple[str, dict]]:
    out = [(f'sigma={s:g}', {'sigma': s}) for s in sigmas]
    if amplitude and p:
        out += [(f'A=+{amplitude:g},p={p:g}', {'bernoulli_amplitude': amplitude, 'bernoulli_p': p}),
                (f'A=-{amplitude:g},p={p:g}', {'bernoulli_amplitude': -amplitude, 'bernoulli_p': p})]
    return out


def plot(results: dict, funcs: list[str], labels: list[str], algs: list[str], path: Path,
         title: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(funcs), figsize=(6.5 * len(funcs), 4.8), squeeze=False)
    width = 0.8 / len(algs)
    for ax, func in zip(axes[0], funcs):
        xs = np.arange(len(labels))
        for k, alg in enumerate(algs):
            cells = [results['cases'][f'{func}/{lab}'][alg] for lab in labels]
            ys = np.array([c['median_true'] for c in cells])
            err = np.array([[c['median_true'] - c['q1_true'] for c in cells],
                            [c['q3_true'] - c['median_true'] for c in cells]])
            ax.bar(xs + (k - (len(algs) - 1) / 2) * width, ys, width, yerr=err, capsize=2,
                   label=alg)
        ax.set_xticks(xs, labels, rotation=25, ha='right')
        ax.set_yscale('log')
        ax.set_ylabel('true value of returned best (median, IQR)')
        ax.set_title(f'{func}: lower is better')
        ax.grid(axis='y', which='both', alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default='bench_noise_out', help='output directory (JSON + PNG)')
    ap.add_argument('--quick', action='store_true',
                    help='small version (D=5, Np=10 on 2 robots, 5 seeds, budget 100)')
    ap.add_argument('--dim', type=int, default=24)
    ap.add_argument('--seeds', type=int, default=6)
    ap.add_argument('--seed0', type=int, default=0, help='first seed (seeds seed0 .. seed0+seeds-1)')
    ap.add_argument('--budget', type=int, default=500, help='evaluations per particle')
    ap.add_argument('--population', type=int, default=24)
    ap.add_argument('--robots', type=int, default=4)
    ap.add_argument('--neighbourhood', default='ring')
    ap.add_argument('--funcs', default='sphere,rosenbrock', help='comma-separated benchmarks')
    ap.add_argument('--algs', default=','.join(ALGS), help='comma-separated algorithms')
    ap.add_argument('--sigmas', default='0,0.05,0.1', help='comma-separated Gaussian sigmas')
    ap.add_argument('--bernoulli-amplitude', type=float, default=0.5,
                    help='|A| of the +A and -A Bernoulli cases (0: none)')
    ap.add_argument('--bernoulli-p', type=float, default=0.05)
    ap.add_argument('--reevaluations', type=int, default=1)
    ap.add_argument('--rep-k', type=int, default=3)
    ap.add_argument('--ocba-n0', type=int, default=2)
    ap.add_argument('--ocba-delta', type=int, default=2)
    ap.add_argument('--ocba-budget', type=int, default=4, help='evaluations per particle per iteration')
    a = ap.parse_args()
    if a.quick:
        a.dim, a.seeds, a.budget, a.population, a.robots = 5, 5, 100, 10, 2
    # Positions stay in the function's domain (run_benchmark sets the bounds from it).
    base = dict(population=a.population, w=0.6, pw=2.0, nw=2.0, vmax=5.12,
                init_low=-5.12, init_high=5.12,
                neighbourhood=a.neighbourhood, reevaluations=a.reevaluations, rep_k=a.rep_k,
                ocba_n0=a.ocba_n0, ocba_delta=a.ocba_delta, ocba_budget=a.ocba_budget)
    funcs = a.funcs.split(',')
    algs = a.algs.split(',')
    noises = noise_cases([float(s) for s in a.sigmas.split(',')], a.bernoulli_amplitude,
                         a.bernoulli_p)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {'settings': vars(a), 'optimiser': base, 'cases': {}}
    t0 = time.time()
    print(f'D={a.dim} Np={a.population} robots={a.robots} {a.neighbourhood} budget={a.budget} '
          f'evaluations/particle, seeds {a.seed0}..{a.seed0 + a.seeds - 1}; cells: median true '
          'value of the returned best (iterations)')
    print(f"{'function':<11}{'noise':<17}" + ''.join(f'{x:>18}' for x in algs))
    for func in funcs:
        for label, noise in noises:
            row = {alg: run_case(alg, func, a.dim, noise, a.seeds, a.budget, a.robots, base,
                                 a.seed0)
                   for alg in algs}
            results['cases'][f'{func}/{label}'] = row
            print(f'{func:<11}{label:<17}' + ''.join(
                f"{row[x]['median_true']:>11.4g} ({row[x]['iterations']:>3})" for x in algs), flush=True)
    results['wall_s'] = time.time() - t0
    (out / 'bench_noise.json').write_text(json.dumps(results, indent=1))
    plot(results, funcs, [lab for lab, _ in noises], algs, out / 'bench_noise.png',
         f'D={a.dim}, Np={a.population} on {a.robots} robots ({a.neighbourhood}), '
         f'{a.budget} evaluations per particle, {a.seeds} seeds')
    print(f'wrote {out / "bench_noise.json"} and {out / "bench_noise.png"} in {results["wall_s"]:.0f} s')


if __name__ == '__main__':
    main()
