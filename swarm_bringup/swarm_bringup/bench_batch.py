"""Benchmark rows of the batch engine, with the in-process row of the same run for the ratio.

``batch`` rows: arenas x robots learning at once, the Table II workload (pso_nr,
N_p = max(24, N), 3 s randomisation + 20 s evaluations; arena area grows with N: side =
sqrt(N / 4) m, at least 1 m); the ``in_process`` row runs the same workload (4 robots)
in the PyBullet in-process runner. RTF is simulated seconds per wall second of one arena during learning;
``robot_s_per_s`` is the aggregate robot-seconds per wall second (arenas x robots x RTF).
Multi-arena rows run once in one process and once spread over ``--workers`` processes.
``batch_table2`` rows: the Di Mario Table II experiment (configs/dimario_table2.yaml)
alone and as 30 seeds together, wall seconds for learning plus the batch engine's own
final test, and with the PyBullet final test.

    python -m swarm_bringup.bench_batch [--quick] [--json FILE] [--shapes 1x4,64x4,...]
        [--workers 2] [--no-table2] [--no-in-process]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from swarm_pso_node.learning import experiment

from sim_bridge.batch.runner import reference_final_test, run_batch
from sim_bridge.inprocess import run_in_process

ROOT = Path(__file__).resolve().parents[2]
SHAPES = '1x4,64x4,16x10,8x20,1x100,1x1000'


def _experiment(robots: int, sim_s: float) -> dict[str, Any]:
    """Table II learning (pso_nr, t_e = 20 s after 3 s of randomisation), N_p = max(24, N),
    enough iterations for about ``sim_s`` of simulated time, no final test."""
    pop = max(24, robots)
    ppr = -(-pop // robots)
    per_iter = (ppr * 2) * (20.0 + 3.0) + 0.6
    iters = max(2, int(sim_s / per_iter) + 1)
    side = max(1.0, math.sqrt(robots / 4.0))
    return experiment.load(ROOT / 'configs' / 'dimario_table2.yaml',
                           [f'robots={robots}', f'optimiser.population={pop}',
                            f'learning.iterations={iters}', 'learning.final_runs=0',
                            f'arena.side={side}', 'seed=3'])


def bench_in_process(robots: int, sim_s: float) -> dict[str, Any]:
    """The in-process PyBullet runner on the same workload as the batch rows."""
    exp = _experiment(robots, sim_s)
    t0 = time.perf_counter()
    learners = run_in_process(exp)
    wall = time.perf_counter() - t0
    sim = max(lr.time for lr in learners)
    return {'name': 'in_process', 'arenas': 1, 'robots': robots, 'rtf': sim / wall,
            'robot_s_per_s': robots * sim / wall, 'sim_s': sim, 'wall_s': wall}


def bench_batch(arenas: int, robots: int, sim_s: float, workers: int = 1) -> dict[str, Any]:
    exp = _experiment(robots, sim_s)
    t0 = time.perf_counter()
    results = run_batch([(exp, seed) for seed in range(arenas)], final_physics='batch',
                        workers=workers)
    wall = time.perf_counter() - t0
    sim = sum(r.sim_time_s for r in results) / arenas
    return {'name': 'batch', 'arenas': arenas, 'robots': robots, 'workers': workers,
            'rtf': sim / wall, 'robot_s_per_s': arenas * robots * sim / wall, 'sim_s': sim,
            'wall_s': wall}


def bench_table2(arenas: int) -> dict[str, Any]:
    exp = experiment.load(ROOT / 'configs' / 'dimario_table2.yaml')
    items = [(exp, seed) for seed in range(1, arenas + 1)]
    t0 = time.perf_counter()
    results = run_batch(items, final_physics='batch')
    own = time.perf_counter() - t0
    t0 = time.perf_counter()
    for r in results:
        reference_final_test(dict(exp, seed=r.seed), r.best_position)
    reference = time.perf_counter() - t0
    sim = sum(r.sim_time_s for r in results) / arenas
    return {'name': 'batch_table2', 'arenas': arenas, 'robots': exp['robots'],
            'rtf': sim / own, 'robot_s_per_s': arenas * exp['robots'] * sim / own,
            'wall_s': own, 'wall_s_with_pybullet_final': own + reference}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--quick', action='store_true', help='fewer Table II seeds (8 instead of 30)')
    ap.add_argument('--json', help='write the rows to this file')
    ap.add_argument('--shapes', default=SHAPES, help='comma-separated ARENASxROBOTS')
    ap.add_argument('--workers', type=int, default=2,
                    help='also run the multi-arena rows on this many processes (1: no)')
    ap.add_argument('--no-table2', action='store_true', help='skip the Table II rows')
    ap.add_argument('--no-in-process', action='store_true', help='skip the in_process row')
    args = ap.parse_args(argv)
    sim_s = 60.0 if args.quick else 240.0
    rows = []

    def show(row: dict[str, Any]) -> None:
        rows.append(row)
        extra = (f"  wall {row['wall_s']:.1f} s (with PyBullet final test "
                 f"{row['wall_s_with_pybullet_final']:.1f} s)"
                 if 'wall_s_with_pybullet_final' in row else '')
        workers = f" ({row['workers']} processes)" if row.get('workers', 1) > 1 else ''
        print(f"{row['name']:<14} {row.get('arenas', 1):>3} x {row['robots']:<5}{workers} rtf/arena "
              f"{row['rtf']:9.1f}x  robot-s/s {row['robot_s_per_s']:10.0f}{extra}", flush=True)

    for shape in args.shapes.split(','):
        try:
            arenas, robots = (int(x) for x in shape.lower().split('x'))
        except ValueError:
            print(f'bench_batch: bad shape {shape!r} (expected ARENASxROBOTS)', file=sys.stderr)
            return 2
        # The 1000-robot arena is slow per arena: one short learning iteration suffices.
        show(bench_batch(arenas, robots, sim_s if robots < 500 else min(sim_s, 30.0)))
        if arenas > 1 and args.workers > 1:
            show(bench_batch(arenas, robots, sim_s, args.workers))
    if not args.no_table2:
        show(bench_table2(1))
        show(bench_table2(30 if not args.quick else 8))
    if not args.no_in_process:
        row = bench_in_process(4, sim_s)
        show(row)
        for b in rows:
            if b['name'] == 'batch' and (b['arenas'], b['robots']) == (64, 4):
                print(f"batch 64x4 ({b['workers']} process(es)) / in_process 4: "
                      f"{b['robot_s_per_s'] / row['robot_s_per_s']:.1f}x robot-seconds per second")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
