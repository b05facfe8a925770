"""Benchmark row ``bridge_lockstep``: the bridge + N trivial responder processes.

    python -m swarm_bringup.bench_bridge [--quick] [--json FILE] [--robots 1,4,10,20]

Per robot count: one bridge process (real PyBullet arena, lockstep) and N
``sim_bridge.responder`` processes (each answers every reading at once), in a DDS domain
of their own with discovery on this machine only. The bridge runs ``--sim-time``
simulated seconds after start-up (every robot answered) and prints its summary as a
JSON line on exit; the RTF is simulated seconds per wall second of that phase. Columns:
``ms_per_step`` = wall per control step; ``arena_ms`` = set_wheels + physics + rays;
``publish_ms`` = filling and publishing clock, poses and N proximity messages;
``wait_ms`` = the rest (DDS round trip to the responders, taking and parsing commands).

Commands are authenticated like a run's (each responder tags them with its robot's key,
the bridge verifies; keys in the log folder); ``--no-auth`` measures without
(``bridge_lockstep_noauth``), the cost of authentication on the hot path.

``--flood RATE``: a flood of RATE forged commands per second (``swarm_bringup.flood
--topic cmd_vel``, spread over the robots' topics) runs in the same domain during each
row (``..._flood``): what invalid traffic costs the lockstep RTF.

The arena side grows with N (4 robots per m^2, at least 1 m) like ``bench_arena``.
Every process started is recorded and stopped by PID (SIGINT, then SIGTERM, SIGKILL).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional, Sequence

from swarm_bringup.free_domain import REGISTRY, claim

ROBOTS_PER_M2 = 4.0
COLUMNS = ('name', 'robots', 'rtf', 'ms_per_step', 'arena_ms', 'publish_ms', 'wait_ms',
           'cpu_ms', 'live', 'timeouts')


def _bridge_argv() -> list[str]:
    # The console script of the installed workspace, else the module (same code).
    prefix = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    for p in prefix:
        script = Path(p) / 'lib' / 'sim_bridge' / 'bridge'
        if script.is_file():
            return [sys.executable, str(script)]
    return [sys.executable, '-m', 'sim_bridge.bridge_node']


def _stop(procs: Sequence[subprocess.Popen]) -> None:
    """SIGINT every process, then SIGTERM, then SIGKILL the ones still running."""
    for sig, grace in ((signal.SIGINT, 5.0), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs if p.poll() is None]
        if not alive:
            return
        for p in alive:
            try:
                p.send_signal(sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace
        for p in alive:
            try:
                p.wait(timeout=max(deadline - time.monotonic(), 0.01))
            except subprocess.TimeoutExpired:
                pass


def _wait_for_summary(bridge: subprocess.Popen, out_path: Path,
                      timeout: float) -> Optional[dict[str, Any]]:
    """The bridge's summary line, once it has printed it (or None if it died without).

    The summary is printed before the DDS teardown, which Fast DDS can rarely turn into
    a spin (eProsima/Fast-DDS#6513): a bridge that does not exit soon after is stopped
    by the caller instead of stalling the benchmark.
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        exited = bridge.poll() is not None
        for line in out_path.read_text(errors='replace').splitlines():
            if line.startswith('{') and '"bridge_summary"' in line:
                try:
                    bridge.wait(timeout=10.0)
                except subprocess.TimeoutExpired:
                    print('bench_bridge: bridge did not exit after its summary; stopping it',
                          file=sys.stderr)
                return json.loads(line)
        if exited:
            return None
        time.sleep(0.1)
    return None


def bench_one(robots: int, sim_s: float, *, raw: bool = True, shm: bool = False,
              startup_timeout: float = 120.0, log_dir: Optional[Path] = None,
              auth: bool = True, flood: float = 0.0) -> dict[str, Any]:
    """Run one bridge with ``robots`` responders for ``sim_s`` simulated seconds."""
    domain = claim(os.getpid(), random.Random())
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    if not shm:
        # A SIGKILLed process would leave its Fast DDS shared-memory segments behind.
        env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    logs = log_dir or Path(tempfile.mkdtemp(prefix='bench_bridge_'))
    side = max(1.0, round(math.sqrt(robots / ROBOTS_PER_M2), 2))
    procs: list[subprocess.Popen] = []
    files = []
    paths: dict = {}
    if auth:
        from swarm_pso_node import keyring
        paths = keyring.write_all(logs, keyring.generate(robots))   # one file per process

    def keys_args(owner: str) -> list[str]:
        return ['-p', f'keys_file:={paths[owner]}'] if paths else []
    try:
        for k in range(robots):
            log = open(logs / f'responder_{k}.log', 'wb')
            files.append(log)
            procs.append(subprocess.Popen(
                [sys.executable, '-m', 'sim_bridge.responder', '--ros-args',
                 '-r', f'__ns:=/robot_{k}', '-p', f'raw_transport:={str(raw).lower()}',
                 *keys_args(f'robot_{k}')],
                env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))
        if flood:
            log = open(logs / 'flood.log', 'wb')
            files.append(log)
            procs.append(subprocess.Popen(
                [sys.executable, '-m', 'swarm_bringup.flood', '--topic', 'cmd_vel',
                 '--rate', str(flood), '--duration', '600', '--wait-subscribers', '120',
                 '--senders', ','.join(f'robot_{k}' for k in range(robots))],
                env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))
        err = open(logs / 'bridge.log', 'wb')
        out_path = logs / 'bridge.out'
        out = open(out_path, 'wb')
        files += [err, out]
        bridge = subprocess.Popen(
            _bridge_argv() + ['--ros-args', '-p', f'robots:={robots}',
                              '-p', f'arena.side:={side}', '-p', f'max_sim_time:={sim_s}',
                              '-p', f'bridge.startup_timeout:={startup_timeout}',
                              '-p', f'raw_transport:={str(raw).lower()}',
                              '-p', f'auth:={str(auth).lower()}', *keys_args('bridge')],
            env=env, stdout=out, stderr=err, stdin=subprocess.DEVNULL)
        procs.append(bridge)
        summary = _wait_for_summary(bridge, out_path, startup_timeout + 60.0 + sim_s)
        if summary is None:
            raise RuntimeError(f'bridge exited with {bridge.returncode}, no summary; see '
                               f'{logs}/bridge.log')
    finally:
        _stop(procs)
        for f in files:
            f.close()
        (REGISTRY / str(domain)).unlink(missing_ok=True)
    return {'name': ('bridge_lockstep' if raw else 'bridge_lockstep_objects')
            + ('' if auth else '_noauth') + ('_flood' if flood else ''),
            'robots': robots, 'rtf': round(summary['rtf'], 2),
            'ms_per_step': round(summary['ms_per_step'], 4),
            'arena_ms': round(summary['arena_ms'], 4),
            'publish_ms': round(summary['publish_ms'], 4),
            'wait_ms': round(summary['wait_ms'], 4),
            'cpu_ms': round(summary['cpu_ms_per_step'], 4),
            'physics_ms': round(summary['physics_ms'], 4),
            'rays_ms': round(summary['rays_ms'], 4),
            'sim_s': round(summary['sim_time'], 3), 'wall_s': round(summary['wall_time'], 3),
            'live': summary['live'], 'timeouts': summary['timeouts'],
            'unauthenticated_commands': summary.get('unauthenticated_commands'),
            'replayed_commands': summary.get('replayed_commands'), 'flood_rate': flood,
            'transport': 'shm' if shm else 'udp', 'arena_side': side}


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    width = {c: 24 if c == 'name' else 11 for c in COLUMNS}
    lines = [' '.join(f'{c:<{width[c]}}' if c == 'name' else f'{c:>{width[c]}}'
                      for c in COLUMNS)]
    for row in rows:
        cells = []
        for c in COLUMNS:
            v = row.get(c, '')
            if c == 'name':
                cells.append(f'{str(v):<{width[c]}}')
            elif isinstance(v, float):
                cells.append(f'{v:>{width[c]}.3f}')
            else:
                cells.append(f'{str(v):>{width[c]}}')
        lines.append(' '.join(cells))
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='20 s simulated per row (else 60 s)')
    ap.add_argument('--json', metavar='FILE', help='write the rows as a JSON list')
    ap.add_argument('--robots', default='1,4,10,20', help='comma-separated robot counts')
    ap.add_argument('--sim-time', type=float, help='simulated seconds per row')
    ap.add_argument('--objects', action='store_true',
                    help='also run with message objects instead of raw bytes (comparison)')
    ap.add_argument('--no-auth', action='store_true',
                    help='commands without per-robot tags (auth=false): the cost of auth')
    ap.add_argument('--flood', type=float, default=0.0, metavar='RATE',
                    help='also run each row under a flood of RATE forged commands/s')
    ap.add_argument('--shm', action='store_true',
                    help='let Fast DDS use shared memory (default: UDPv4 only)')
    args = ap.parse_args(argv)
    try:
        counts = [int(x) for x in args.robots.split(',') if x.strip()]
    except ValueError:
        print(f'bench_bridge: --robots must be comma-separated integers, got {args.robots!r}',
              file=sys.stderr)
        return 2
    if args.flood < 0:
        ap.error('--flood must be >= 0')
    sim_s = args.sim_time or (20.0 if args.quick else 60.0)
    rows = []
    for raw in ((True, False) if args.objects else (True,)):
        for n in counts:
            for flood in ((0.0, args.flood) if args.flood else (0.0,)):
                row = bench_one(n, sim_s, raw=raw, shm=args.shm, auth=not args.no_auth,
                                flood=flood)
                rows.append(row)
                print(f"{row['name']:<24} robots {n:>3}  rtf {row['rtf']:8.1f}x  "
                      f"{row['ms_per_step']:.3f} ms/step", file=sys.stderr, flush=True)
    print(format_table(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == '__main__':
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
