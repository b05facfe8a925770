"""Benchmark of the PyBullet arena alone (no ROS): real-time factor vs number of robots.

    python -m swarm_bringup.bench_arena [--quick] [--json FILE] [--robots 1,4,10]
                                     [--ir-backend analytic|bullet]

Robots run a Braitenberg avoider with a little random steering so that they hit walls
and each other. The arena side grows with N to keep the density of the 4-robot,
1 m x 1 m set-up (Di Mario & Martinoli) unless --side is given. Timings: `ms_per_step`
is the wall time of set_wheels + step (physics + ray casts + bookkeeping) per control
period; `physics_ms_per_step` and `ray_ms_per_step` come from the arena's own
accumulators, `python_ms_per_step` is the rest. The controller is not timed.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any, Sequence

import numpy as np

from sim_bridge.arena import Arena, ArenaConfig

DEFAULT_ROBOTS = (1, 4, 10, 20, 50)
ROBOTS_PER_M2 = 4.0


def braitenberg(proximity: np.ndarray, bearings: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
    """(N, S) activations -> (N, 2) wheels: turn away from the side that sees more."""
    left = np.clip(np.sin(bearings), 0.0, None)      # (S,) weight of left-hand sensors
    right = np.clip(-np.sin(bearings), 0.0, None)
    front = np.clip(np.cos(bearings), 0.0, None)
    seen_left = proximity @ left
    seen_right = proximity @ right
    ahead = proximity @ front
    base = 1.0 - ahead
    wobble = 0.1 * rng.standard_normal(proximity.shape[0])
    # Obstacle on the right slows the left wheel (turn left) and vice versa; an
    # obstacle ahead adds a spin to the right so that head-on stalls break.
    wheels = np.stack([base - 2.0 * seen_right + ahead + wobble,
                       base - 2.0 * seen_left - ahead - wobble], axis=1)
    return np.clip(wheels, -1.0, 1.0)


def bench_arena(robots_list: Sequence[int] = DEFAULT_ROBOTS, sim_seconds: float = 60.0,
                profile: str = 'khepera3', substeps: int = 8, seed: int = 0,
                side: float | None = None,
                ir_backend: str = 'analytic') -> list[dict[str, Any]]:
    """Run each robot count for `sim_seconds` of simulated time; one row per count."""
    rows: list[dict[str, Any]] = []
    for n in robots_list:
        arena_side = side if side is not None else min(20.0, max(1.0, math.sqrt(n / ROBOTS_PER_M2)))
        config = ArenaConfig(n_robots=n, profile=profile, side=arena_side,
                             substeps=substeps, seed=seed, ir_backend=ir_backend)
        rng = np.random.default_rng(seed)
        with Arena(config) as arena:
            radius = arena.profile.radius
            bearings = np.asarray(arena.profile.ir_bearings)
            readings = arena.reset(seed=seed)
            steps = max(1, int(round(sim_seconds / config.control_period)))
            arena.reset_timing()
            wall = 0.0
            min_wall = math.inf
            min_pair = math.inf
            for _ in range(steps):
                wheels = braitenberg(readings.proximity, bearings, rng)
                t0 = time.perf_counter()
                arena.set_wheels(wheels)
                readings = arena.step()
                wall += time.perf_counter() - t0
                xy = readings.poses[:, :2]
                min_wall = min(min_wall, float((arena_side / 2 - np.abs(xy)).min() - radius))
                if n > 1:
                    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
                    d[np.diag_indices(n)] = np.inf
                    min_pair = min(min_pair, float(d.min() - 2 * radius))
            sim_s = steps * config.control_period
            timing = arena.timing
            physics_ms = timing['physics_s'] / steps * 1e3
            ray_ms = timing['rays_s'] / steps * 1e3
            ms = wall / steps * 1e3
            rows.append({
                'name': 'arena', 'robots': n, 'profile': arena.profile.name,
                'side_m': round(arena_side, 3), 'substeps': substeps,
                'rays_per_step': n * arena.n_sensors * arena.profile.ir_rays_per_sensor,
                'sim_s': round(sim_s, 3), 'wall_s': round(wall, 4),
                'rtf': round(sim_s / wall, 1) if wall > 0 else math.inf,
                'ms_per_step': round(ms, 4),
                'physics_ms_per_step': round(physics_ms, 4),
                'ray_ms_per_step': round(ray_ms, 4),
                'python_ms_per_step': round(max(0.0, ms - physics_ms - ray_ms), 4),
                # < 0: penetration (m); the guard acts beyond WALL_GUARD.
                'min_wall_clearance_m': round(min_wall, 6),
                'min_pair_gap_m': round(min_pair, 6) if n > 1 else None,
                'wall_corrections': arena.stats['wall_corrections'],
                'tilt_corrections': arena.stats['tilt_corrections'],
            })
    return rows


def format_table(rows: list[dict[str, Any]]) -> str:
    """Plain-text table of the main columns."""
    cols = ('robots', 'side_m', 'rays_per_step', 'rtf', 'ms_per_step', 'physics_ms_per_step',
            'ray_ms_per_step', 'python_ms_per_step', 'min_wall_clearance_m', 'min_pair_gap_m',
            'wall_corrections')
    head = ' '.join(f'{c:>12.12}' for c in cols)
    lines = [head]
    for row in rows:
        lines.append(' '.join(f'{str(row[c]):>12.12}' for c in cols))
    return '\n'.join(lines)


def _counts(text: str) -> list[int]:
    """'1,4,10' -> [1, 4, 10] (argparse type for --robots)."""
    try:
        return [int(part) for part in text.split(',') if part]
    except ValueError:
        raise argparse.ArgumentTypeError(f'invalid robot count list: {text!r}') from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='10 s of simulated time, 1/4/10 robots')
    parser.add_argument('--json', metavar='FILE', help='write the rows as JSON')
    parser.add_argument('--robots', type=_counts, nargs='+',
                        help='robot counts (space- or comma-separated)')
    parser.add_argument('--ir-backend', default='analytic', choices=('analytic', 'bullet'))
    parser.add_argument('--seconds', type=float, help='simulated seconds per row')
    parser.add_argument('--profile', default='khepera3')
    parser.add_argument('--substeps', type=int, default=8)
    parser.add_argument('--side', type=float, default=None, help='fixed arena side (m)')
    parser.add_argument('--seed', type=int, default=0)
    args = parser.parse_args(argv)
    robots = ([n for group in args.robots for n in group] if args.robots
              else ((1, 4, 10) if args.quick else DEFAULT_ROBOTS))
    seconds = args.seconds or (10.0 if args.quick else 60.0)
    try:
        rows = bench_arena(robots, seconds, profile=args.profile, substeps=args.substeps,
                           seed=args.seed, side=args.side, ir_backend=args.ir_backend)
    except ValueError as exc:
        print(f'bench_arena: {exc}', file=sys.stderr)
        return 2
    print(format_table(rows))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as handle:
            json.dump(rows, handle, indent=2)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
