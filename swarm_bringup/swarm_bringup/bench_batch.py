"""Benchmark rows of the batch engine, with the in-process row of the same run for the ratio.

``batch`` rows: arenas x robots learning at once, the Table II workload (pso_nr,
N_p = max(24, N), 3 s randomisation + 20 s evaluations; arena area grows with N: side =
sqrt(N / 4) m, at least 1 m); the ``in_process`` row runs the same workload (4 robots)
in the PyBullet in-process runner. RTF is simulated seconds per wall second of one arena during learning;
``robot_s_per_s`` is the aggregate robot-seconds per wall second (arenas x robots x RTF).
Every batch row names its ``backend`` (numba: the compiled kernel, numpy: the reference)
and ``threads`` (the compiled backend's); each shape runs with every backend of
``--backends`` (numpy only up to ``--numpy-max`` robots per arena: it is slow), and the
rows give ``kernel_share`` (the share of wall time in the compiled kernel; the rest is
Python: agents, bookkeeping, noise draws) and a ``breakdown`` of the wall time (set-up,
noise draws, stepping, exchanges, final records, the per-evaluation Python) with the
process's CPU seconds (robot-s per CPU-s varies less with the machine's load than wall
time), ``vs_numpy`` (robot-s/s over the numpy row of the same shape) and
``vs_in_process`` (over the in_process row of this run). The kernel's start-up is
reported apart (``kernel`` row): ``load_s`` in this process (from numba's cache) and
``compile_s`` in a fresh process with an empty cache (``--no-compile`` skips that).
Multi-arena rows also run spread over ``--workers`` processes.
A shape with more robots than learning allows (1x10000) is a ``batch_physics`` row: the
engine alone, random controllers, no learning.
``batch_table2`` rows: the Di Mario Table II experiment (configs/dimario_table2.yaml)
alone and as 30 seeds together, wall seconds for learning plus the batch engine's own
final test, and the PyBullet final test apart.

    python -m swarm_bringup.bench_batch [--quick] [--json FILE] [--shapes 1x4,64x4,...]
        [--backends numba,numpy] [--threads N] [--workers 2] [--no-table2] [--no-in-process]
        [--papers | --only-papers]

``paper`` rows (``--papers``): measured subsets of the full-size reproductions (10 runs
of one pugh2009 level; 10 runs of 3 of the 50 iterations of Di Mario's Table I arm, 1
and 8 robots) and their extrapolation to the full size (wall per run x runs, x the
iterations left out), labelled as such.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from swarm_pso_node.learning import experiment

from sim_bridge.batch import runner
from sim_bridge.batch.runner import BACKENDS, backend_of, reference_final_test, run_batch
from sim_bridge.inprocess import run_in_process

ROOT = Path(__file__).resolve().parents[2]
SHAPES = '1x4,64x4,16x10,1x100,1x1000,1x10000'


def _experiment(robots: int, sim_s: float, backend: str = 'auto') -> dict[str, Any]:
    """Table II learning (pso_nr, t_e = 20 s after 3 s of randomisation), N_p = max(24, N),
    enough iterations for about ``sim_s`` of simulated time, no final test."""
    pop = max(24, robots)
    ppr = -(-pop // robots)
    per_iter = (ppr * 2) * (20.0 + 3.0) + 0.6
    iters = max(1 if robots >= 1000 else 2, int(sim_s / per_iter) + 1)
    side = min(experiment.PARAMETERS['arena']['side'].high, max(1.0, math.sqrt(robots / 4.0)))
    return experiment.load(ROOT / 'configs' / 'dimario_table2.yaml',
                           [f'robots={robots}', f'optimiser.population={pop}',
                            f'learning.iterations={iters}', 'learning.final_runs=0',
                            'learning.pool_runs=0', f'arena.side={side}', 'seed=3',
                            f'batch.backend={backend}'])


def _threads(backend: str) -> int:
    if backend != 'numba':
        return 1
    import numba
    return numba.get_num_threads()


def bench_kernel(compile_cold: bool) -> dict[str, Any]:
    """The compiled kernel's start-up: loaded here (numba's cache), compiled afresh apart."""
    from sim_bridge.batch import kernel
    row = {'name': 'kernel', 'backend': 'numba', 'threads': _threads('numba')}
    stats = kernel.warm_up()
    row.update(load_s=stats['seconds'], loaded_from_cache=stats['cache_misses'] == 0)
    if compile_cold:
        with tempfile.TemporaryDirectory() as cache:
            out = subprocess.run([sys.executable, '-m', 'sim_bridge.batch.kernel'], check=True,
                                 capture_output=True, text=True, timeout=1800,
                                 env=dict(os.environ, NUMBA_CACHE_DIR=cache))
        row['compile_s'] = json.loads(out.stdout.strip().splitlines()[-1])['seconds']
    return row


def bench_in_process(robots: int, sim_s: float) -> dict[str, Any]:
    """The in-process PyBullet runner on the same workload as the batch rows."""
    exp = _experiment(robots, sim_s)
    t0 = time.perf_counter()
    learners = run_in_process(exp)
    wall = time.perf_counter() - t0
    sim = max(lr.time for lr in learners)
    return {'name': 'in_process', 'arenas': 1, 'robots': robots, 'rtf': sim / wall,
            'robot_s_per_s': robots * sim / wall, 'sim_s': sim, 'wall_s': wall}


def bench_batch(arenas: int, robots: int, sim_s: float, workers: int = 1,
                backend: str = 'numba') -> dict[str, Any]:
    exp = _experiment(robots, sim_s, backend)
    k0 = _kernel_seconds(backend)
    parts0 = dict(runner.TIMINGS)
    c0, t0 = time.process_time(), time.perf_counter()
    results = run_batch([(exp, seed) for seed in range(arenas)], final_physics='batch',
                        workers=workers)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = sum(r.sim_time_s for r in results) / arenas
    row = {'name': 'batch', 'arenas': arenas, 'robots': robots, 'workers': workers,
           'backend': backend, 'threads': _threads(backend),
           'rtf': sim / wall, 'robot_s_per_s': arenas * robots * sim / wall, 'sim_s': sim,
           'wall_s': wall}
    if backend == 'numba' and workers == 1:
        row['kernel_share'] = (_kernel_seconds(backend) - k0) / wall
    if workers == 1:
        row['breakdown'] = _breakdown(parts0, wall)
        row['cpu_s'] = cpu
    return row


def _breakdown(before: dict[str, float], wall: float) -> dict[str, float]:
    """Shares of ``wall`` by part of the batch runner since ``before`` (runner.TIMINGS);
    ``python``: the rest (per-evaluation Python: next_task, tell, phases, records)."""
    parts = {k: (runner.TIMINGS[k] - before[k]) / wall for k in runner.TIMINGS}
    parts['python'] = 1.0 - sum(parts.values())
    return parts


def _kernel_seconds(backend: str) -> float:
    """Wall seconds spent in the compiled kernel so far (the rest of a row is Python)."""
    if backend != 'numba':
        return 0.0
    from sim_bridge.batch import kernel
    return kernel.TIMINGS['seconds']


def bench_physics(robots: int, sim_s: float, backend: str) -> dict[str, Any]:
    """One arena of ``robots`` (more than learning allows) running random recurrent
    controllers for ``sim_s``: the engine alone (sensing, controller, motion, contacts on
    the sparse grid), no learning."""
    import numpy as np

    from sim_bridge.batch import ArenaSpec, BatchCycle, BatchWorld
    from swarm_pso_node.learning.robot_profile import load_profile
    profile = load_profile('khepera3')
    side = min(experiment.PARAMETERS['arena']['side'].high, max(1.0, math.sqrt(robots / 4.0)))
    world = BatchWorld(profile, robots, [ArenaSpec(side, 3, profile.ir_noise, profile.wheel_slip)],
                       0.128)
    cycle = BatchCycle(world.m, world.n_sensors, 0.0)
    rng = np.random.default_rng(3)
    cycle.start(list(range(world.m)), rng.uniform(-20, 20, (world.m, cycle.dim)),
                rng.uniform(-1, 1, (world.m, 2)))
    cycle.score(list(range(world.m)))
    steps = max(1, int(round(sim_s / 0.128)))
    ir, slip = np.zeros((1, steps, robots, world.n_sensors)), np.ones((1, steps, robots, 2))
    world.draw_noise_into(0, ir[0], slip[0])
    t0 = time.perf_counter()
    if backend == 'numba':
        from sim_bridge.batch.kernel import CompiledStepper
        CompiledStepper(world, cycle, np.ones((world.m, 1), dtype=bool)).advance(0, steps, ir, slip)
    else:
        with np.errstate(divide='ignore', invalid='ignore'):
            for t in range(steps):
                measured, true = world.sense(ir[0, t])
                world.step(cycle.step(measured, measured), slip[0, t])
    wall = time.perf_counter() - t0
    sim = steps * 0.128
    return {'name': 'batch_physics', 'arenas': 1, 'robots': robots, 'backend': backend,
            'threads': _threads(backend), 'rtf': sim / wall, 'robot_s_per_s': robots * sim / wall,
            'sim_s': sim, 'wall_s': wall}


def bench_table2(arenas: int, backend: str = 'numba', pybullet: bool = True,
                 workers: int = 1) -> dict[str, Any]:
    """Table II as published (learning, pool re-test, the batch engine's final test); the
    PyBullet final test of every run timed apart. ``workers``: processes (then no
    breakdown: the parts are timed in the workers)."""
    exp = experiment.load(ROOT / 'configs' / 'dimario_table2.yaml', [f'batch.backend={backend}'])
    items = [(exp, seed) for seed in range(1, arenas + 1)]
    k0 = _kernel_seconds(backend)
    parts0 = dict(runner.TIMINGS)
    c0, t0 = time.process_time(), time.perf_counter()
    results = run_batch(items, final_physics='batch', workers=workers)
    own, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = sum(r.sim_time_s for r in results) / arenas
    row = {'name': 'batch_table2', 'arenas': arenas, 'robots': exp['robots'],
           'workers': workers, 'backend': backend, 'threads': _threads(backend),
           'rtf': sim / own, 'robot_s_per_s': arenas * exp['robots'] * sim / own,
           'wall_s': own}
    if workers == 1:
        if backend == 'numba':
            row['kernel_share'] = (_kernel_seconds(backend) - k0) / own
        row['breakdown'] = _breakdown(parts0, own)
        row['cpu_s'] = cpu
    if pybullet:
        t0 = time.perf_counter()
        for r in results:
            reference_final_test(dict(exp, seed=r.seed), r.best_position)
        row['pybullet_final_s'] = time.perf_counter() - t0
    return row


# The full-size reproductions (engine issue, "Then"): a measured subset of each and its
# extrapolation to the full size. (name, config, overrides, runs measured, iterations
# measured (None: all), runs of the full reproduction.)
PAPERS = (
    # pugh2009: 100 runs per level; one level (PSO, ring, offset s = 0.1) as configured.
    ('pugh2009 level', 'configs/pugh2009_heterogeneous.yaml', [], 10, None, 100),
    # Di Mario's full-time arm (Table I, 50 iterations of 100 particles x 2 x 153 s):
    # 100 runs for each of 1, 2, 4, 8 robots; measured 3 of the 50 iterations, learning only.
    ('dimario table1 1 robot', 'configs/dimario_table1.yaml',
     ['robots=1', 'learning.final_runs=0', 'learning.pool_runs=0'], 10, 3, 100),
    ('dimario table1 8 robots', 'configs/dimario_table1.yaml',
     ['robots=8', 'learning.final_runs=0', 'learning.pool_runs=0'], 10, 3, 100),
)


def bench_paper(name: str, config: str, sets: list[str], runs: int, iterations: int | None,
                full_runs: int, pybullet: bool = True) -> dict[str, Any]:
    """``runs`` runs of a reproduction's config in one batch (learning, pool re-test and
    the batch engine's final test; with ``iterations``: that many iterations, learning
    only), and the extrapolation to ``full_runs`` runs of the full length: wall per run
    x full_runs (x the full run's simulated time over the measured one, the iterations
    left out as long as the last measured). The PyBullet final test of one run is timed
    apart (then x full_runs)."""
    full = experiment.load(ROOT / config, sets)
    exp = experiment.load(ROOT / config, sets + ([f'learning.iterations={iterations}']
                                                 if iterations else []))
    c0, t0 = time.process_time(), time.perf_counter()
    results = run_batch([(exp, seed) for seed in range(1, runs + 1)], final_physics='batch')
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = sum(r.sim_time_s for r in results) / runs
    # Wall time grows with simulated time; the iterations left out are as long as the last
    # one measured (the first is shorter: pso_nr re-tests no personal bests in it).
    done = [rec['sim_time'] for rec in results[0].records[0] if rec['type'] == 'iteration']
    left = full['learning']['iterations'] - exp['learning']['iterations']
    scale = 1.0 if not left else (sim + left * (done[-1] - done[-2])) / sim
    row = {'name': 'paper', 'paper': name, 'arenas': runs, 'robots': exp['robots'],
           'backend': backend_of(exp), 'threads': _threads(backend_of(exp)), 'wall_s': wall,
           'rtf': sim / wall, 'robot_s_per_s': runs * exp['robots'] * sim / wall,
           'iterations': exp['learning']['iterations'],
           'full_iterations': full['learning']['iterations'], 'full_runs': full_runs,
           'full_sim_s': sim * scale, 'extrapolated_s': wall / runs * scale * full_runs,
           'cpu_s': cpu,
           'extrapolated_cpu_s': cpu / runs * scale * full_runs}
    if pybullet and full['learning']['final_runs'] > 0:
        t0 = time.perf_counter()
        reference_final_test(dict(full, seed=results[0].seed), results[0].best_position)
        row['pybullet_final_s'] = time.perf_counter() - t0
        row['extrapolated_pybullet_s'] = row['pybullet_final_s'] * full_runs
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--quick', action='store_true', help='fewer Table II seeds (8 instead of 30)')
    ap.add_argument('--json', help='write the rows to this file')
    ap.add_argument('--shapes', default=SHAPES, help='comma-separated ARENASxROBOTS')
    ap.add_argument('--backends', default='numba,numpy',
                    help='comma-separated batch backends to run each shape with')
    ap.add_argument('--numpy-max', type=int, default=1000,
                    help='run the numpy backend only up to this many robots per arena')
    ap.add_argument('--threads', type=int, default=None,
                    help="the compiled backend's threads (default: numba's, the cores)")
    ap.add_argument('--workers', type=int, default=2,
                    help='also run the multi-arena rows on this many processes (1: no)')
    ap.add_argument('--no-table2', action='store_true', help='skip the Table II rows')
    ap.add_argument('--papers', action='store_true',
                    help='also time measured subsets of the full-size reproductions (pugh2009, '
                         "Di Mario's Table I arm) and extrapolate them (minutes)")
    ap.add_argument('--only-papers', action='store_true', help='only the --papers rows')
    ap.add_argument('--no-pybullet-final', action='store_true',
                    help='Table II rows without the PyBullet final test')
    ap.add_argument('--no-in-process', action='store_true', help='skip the in_process row')
    ap.add_argument('--no-compile', action='store_true',
                    help='do not time a cold compile of the kernel (a fresh process)')
    args = ap.parse_args(argv)
    backends = [b for b in args.backends.split(',') if b]
    for b in backends:
        if b not in BACKENDS:
            print(f'bench_batch: unknown backend {b!r} (known: {", ".join(BACKENDS)})',
                  file=sys.stderr)
            return 2
    try:
        shapes = [tuple(int(x) for x in shape.lower().split('x')) for shape in args.shapes.split(',')]
        if any(len(sh) != 2 or min(sh) < 1 for sh in shapes):
            raise ValueError
    except ValueError:
        print(f'bench_batch: bad --shapes {args.shapes!r} (expected ARENASxROBOTS,...)',
              file=sys.stderr)
        return 2
    if 'numba' in backends:
        try:
            backend_of({'batch': {'backend': 'numba'}})
        except ValueError as exc:
            print(f'bench_batch: {exc}', file=sys.stderr)
            return 2
        if args.threads is not None:
            import numba
            numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    sim_s = 60.0 if args.quick else 240.0
    rows: list[dict[str, Any]] = []

    def show(row: dict[str, Any]) -> None:
        rows.append(row)
        if row['name'] == 'paper':
            part = (f"{row['iterations']} of {row['full_iterations']} iterations"
                    if row['iterations'] != row['full_iterations'] else 'full length')
            pyb = (f"; PyBullet final test {row['pybullet_final_s']:.1f} s per run, "
                   f"x {row['full_runs']}: {row['extrapolated_pybullet_s'] / 60:.0f} min"
                   if 'pybullet_final_s' in row else '')
            print(f"paper {row['paper']}: {row['arenas']} runs ({part}) in {row['wall_s']:.1f} s "
                  f"({row['robot_s_per_s']:.0f} robot-s/s); extrapolated to {row['full_runs']} "
                  f"full runs: {row['extrapolated_s'] / 60:.0f} min (CPU {row['cpu_s']:.1f} s, "
                  f"extrapolated {row['extrapolated_cpu_s'] / 60:.0f} CPU-min){pyb}", flush=True)
            return
        if row['name'] == 'kernel':
            cold = f", compiled afresh in {row['compile_s']:.1f} s" if 'compile_s' in row else ''
            print(f"kernel: loaded in {row['load_s']:.2f} s "
                  f"({'from the cache' if row['loaded_from_cache'] else 'compiled'}){cold}",
                  flush=True)
            return
        extra = f"  wall {row['wall_s']:.2f} s" if row['name'] == 'batch_table2' else ''
        if 'pybullet_final_s' in row:
            extra += f" (+ PyBullet final test {row['pybullet_final_s']:.1f} s)"
        if 'kernel_share' in row:
            extra += f"  kernel {100 * row['kernel_share']:.0f} % of wall"
        workers = f" ({row['workers']} processes)" if row.get('workers', 1) > 1 else ''
        backend = f" {row['backend']}/{row['threads']}t" if 'backend' in row else ''
        print(f"{row['name']:<14} {row.get('arenas', 1):>3} x {row['robots']:<5}{backend}{workers} "
              f"rtf/arena {row['rtf']:9.1f}x  robot-s/s {row['robot_s_per_s']:10.0f}{extra}",
              flush=True)
        if 'breakdown' in row:
            print('    wall: ' + ', '.join(f'{k} {100 * v:.0f} %'
                                           for k, v in row['breakdown'].items())
                  + f"; CPU {row['cpu_s']:.1f} s of both cores (load-robust: robot-s per "
                  f"CPU-s {row['robot_s_per_s'] * row['wall_s'] / row['cpu_s']:.0f})", flush=True)

    if args.only_papers:
        for paper in PAPERS:
            show(bench_paper(*paper, pybullet=not args.no_pybullet_final))
        if args.json:
            Path(args.json).write_text(json.dumps(rows, indent=2))
        return 0
    if 'numba' in backends:
        show(bench_kernel(not args.no_compile))
    most = experiment.PARAMETERS['']['robots'].high
    for arenas, robots in shapes:
        # Large arenas are slow per arena: one short learning iteration suffices.
        span = sim_s if robots < 500 else min(sim_s, 30.0)
        for backend in backends:
            if backend == 'numpy' and robots > args.numpy_max:
                continue
            if robots > most:        # more robots than learning runs with: the engine alone
                show(bench_physics(robots, 12.8 if args.quick else 25.6, backend))
                continue
            show(bench_batch(arenas, robots, span, backend=backend))
            if arenas > 1 and args.workers > 1:
                show(bench_batch(arenas, robots, span, args.workers, backend=backend))
    if not args.no_table2:
        for backend in backends:
            show(bench_table2(1, backend, not args.no_pybullet_final))
            show(bench_table2(30 if not args.quick else 8, backend, False))
            if args.workers > 1:
                show(bench_table2(30 if not args.quick else 8, backend, False, args.workers))
    if args.papers:
        for paper in PAPERS:
            show(bench_paper(*paper, pybullet=not args.no_pybullet_final))
    if not args.no_in_process:
        show(bench_in_process(4, sim_s))
    _ratios(rows)
    for row in rows:
        if 'vs_numpy' in row or 'vs_in_process' in row:
            print(f"{row['name']} {row['arenas']}x{row['robots']} {row['backend']}"
                  f"{' (%d processes)' % row['workers'] if row.get('workers', 1) > 1 else ''}: "
                  + ', '.join(f'{k} {row[k]:.1f}x' for k in ('vs_numpy', 'vs_in_process') if k in row))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


def _ratios(rows: list[dict[str, Any]]) -> None:
    """Each batch row's robot-s/s over the numpy row of its shape and the in_process row."""
    ref = {(r['name'], r['arenas'], r['robots'], r.get('workers', 1)): r['robot_s_per_s']
           for r in rows if r.get('backend') == 'numpy'}
    in_process = next((r['robot_s_per_s'] for r in rows if r['name'] == 'in_process'), None)
    for r in rows:
        if 'backend' not in r or r['name'] == 'kernel':
            continue
        key = (r['name'], r['arenas'], r['robots'], r.get('workers', 1))
        if r['backend'] != 'numpy' and key in ref:
            r['vs_numpy'] = r['robot_s_per_s'] / ref[key]
        if in_process:
            r['vs_in_process'] = r['robot_s_per_s'] / in_process


if __name__ == '__main__':
    sys.exit(main())
