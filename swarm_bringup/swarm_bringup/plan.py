"""Plan a limited-time learning run (Di Mario & Martinoli 2014, Eqs. 3, 4, 6, 7).

Example (Table II)::

    scripts/plan --budget 2h --robots 4 --dim 24 --eval 20 --reevaluations 1
    scripts/plan --budget 2h --robots 4 --dim 24 --eval 20 --reevaluations 1 --json

Durations accept seconds (``7200``, ``20s``), minutes (``120m``), hours (``2h``)
and combinations (``1h30m``). Invalid input exits with status 2.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from typing import Sequence

from swarm_pso_node.learning.planner import POSE_RANDOMISATION_S, plan

_UNITS = {'h': 3600.0, 'm': 60.0, 's': 1.0}
_NUMBER = r'(?:\d+(?:\.\d*)?|\.\d+)'
_TOKEN = re.compile(rf'({_NUMBER})\s*([hms])', re.IGNORECASE)


def parse_duration(text: str) -> float:
    """Seconds in ``text``: ``7200``, ``20s``, ``120m``, ``2h``, ``1h30m``; else ValueError."""
    s = str(text).strip()
    if re.fullmatch(_NUMBER, s):
        return float(s)
    pos, total, seen = 0, 0.0, False
    for m in _TOKEN.finditer(s):
        if s[pos:m.start()].strip():
            break
        total += float(m.group(1)) * _UNITS[m.group(2).lower()]
        pos, seen = m.end(), True
    if not seen or s[pos:].strip():
        raise ValueError(f'invalid duration {text!r} (use e.g. 7200, 20s, 120m, 2h, 1h30m)')
    return total


def _duration(text: str) -> float:
    try:
        value = parse_duration(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f'duration must be > 0, got {text!r}')
    return value


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f'{h}h{m:02d}m{sec:02d}s'


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='plan', description='Choose population and iterations for a wall-clock budget '
        '(Di Mario & Martinoli 2014, Eqs. 3, 4, 6, 7).')
    p.add_argument('--budget', type=_duration, required=True,
                   help='wall-clock budget t_wc (7200, 120m, 2h)')
    p.add_argument('--robots', type=int, required=True, help='number of robots N_rob')
    p.add_argument('--dim', type=int, required=True, help='search-space dimension D')
    p.add_argument('--eval', type=_duration, required=True, dest='eval_s',
                   help='evaluation span t_e (robot seconds), e.g. 20 or 20s')
    p.add_argument('--reevaluations', type=int, default=1, help='re-evaluations N_re (default 1)')
    p.add_argument('--population', type=int, default=None,
                   help='N_p (default max(D, N_rob), Eq. 6)')
    p.add_argument('--iterations', type=int, default=None,
                   help='N_i (default: fill the budget, Eq. 7)')
    p.add_argument('--arena-side', type=float, default=1.0, help='arena side in m (default 1.0)')
    p.add_argument('--max-speed', type=float, default=0.25,
                   help='robot max speed in m/s (default 0.25)')
    g = p.add_mutually_exclusive_group()
    g.add_argument('--randomise', action='store_true',
                   help=f'count {POSE_RANDOMISATION_S:g} s of pose randomisation per evaluation')
    g.add_argument('--randomise-s', type=_duration, default=None,
                   help='count this much pose randomisation per evaluation')
    p.add_argument('--json', action='store_true', help='print the plan as one JSON object')
    return p


def format_table(result: dict) -> str:
    rows = [
        ('robots N_rob', result['robots']),
        ('dimension D', result['dim']),
        ('population N_p', result['population']),
        ('particles per robot', f"{result['particles_per_robot']} (ceil(N_p / N_rob))"),
        ('iterations N_i', result['iterations']),
        ('evaluation span t_e',
         f"{result['eval_s']:g} s (min {result['min_eval_s']:g} s to cross the arena)"),
        ('re-evaluations N_re', result['reevaluations']),
        ('pose randomisation', f"{result['randomise_s']:g} s per evaluation"),
        ('evaluations per robot per iteration', result['evaluations_per_robot_per_iteration']),
        ('wall-clock time t_wc (Eq. 4)',
         f"{result['wall_clock_s']:g} s = {_hms(result['wall_clock_s'])}"),
        ('budget', f"{result['budget_s']:g} s = {_hms(result['budget_s'])}"),
        ('total evaluation time t_tot (Eq. 3)',
         f"{result['total_eval_s']:g} s = {result['total_eval_s'] / 3600:.1f} h"),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f'{k:<{width}}  {v}' for k, v in rows]
    lines += [f'warning: {w}' for w in result['warnings']]
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)          # exits 2 with a message on bad syntax
    randomise = POSE_RANDOMISATION_S if args.randomise else (args.randomise_s or 0.0)
    try:
        result = plan(args.budget, args.robots, args.dim, args.eval_s, args.reevaluations,
                      population=args.population, iterations=args.iterations,
                      arena_side=args.arena_side, max_speed=args.max_speed, randomise_s=randomise)
    except ValueError as exc:
        parser.error(str(exc))              # prints usage + message, exits 2
    print(json.dumps(result, indent=2) if args.json else format_table(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
