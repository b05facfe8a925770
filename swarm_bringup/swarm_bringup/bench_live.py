"""What the live view costs a run: smoke runs of the ros engine, alternately without and
with the live node (``live_node``) and a Foxglove-protocol client subscribed to every
channel; prints the bridge's RTF of each run and the ratio of the medians.

    python -m swarm_bringup.bench_live [--reps 3] [--iterations 30] [--source markers]

The live node joins once the run folder has its experiment.yaml, so the first second or
so of a run is stepped without it (the runs last ~10-20 wall seconds). On a shared
machine the spread between runs can exceed the cost: read the numbers with the spread.

    python -m swarm_bringup.bench_live --engine inprocess|batch [--reps 3] [--iterations 30]

runs the engine in this process, without and with the live view (``live.EngineFeed``
at 10 Hz and a client subscribed to every channel, connected before the run starts);
the RTF is the simulated seconds of the records over the wall seconds of the run (batch:
its own final test, no PyBullet; a first short run loads the compiled kernel).
"""
from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any



def _root() -> Path:
    # Installed (symlinked) or in the source tree: the repository holds scripts/run_swarm.sh.
    for p in [Path.cwd(), *Path(__file__).resolve().parents]:
        if (p / 'scripts' / 'run_swarm.sh').is_file():
            return p
    raise SystemExit('bench_live: run from the repository (scripts/run_swarm.sh not found)')


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _client(port: int, stop: threading.Event, counts: dict) -> None:
    import websockets

    async def run() -> None:
        for _ in range(200):
            try:
                ws = await websockets.connect(f'ws://127.0.0.1:{port}',
                                              subprotocols=['foxglove.sdk.v1'], max_size=None)
                break
            except OSError:
                await asyncio.sleep(0.1)
        else:
            return
        async with ws:
            subscribed: set[int] = set()
            while not stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg['op'] == 'advertise':
                        new = [c for c in msg['channels'] if c['id'] not in subscribed]
                        subscribed |= {c['id'] for c in new}
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                            {'id': c['id'], 'channelId': c['id']} for c in new]}))
                else:
                    counts['messages'] = counts.get('messages', 0) + 1

    asyncio.run(run())


def _client_process(port: int, stop: Any, messages: Any) -> None:
    """_client in its own process (the engines' runs: no share of this one's GIL)."""
    local = threading.Event()
    counts: dict = {}
    watcher = threading.Thread(target=lambda: (stop.wait(), local.set()), daemon=True)
    watcher.start()
    _client(port, local, counts)
    messages.value = counts.get('messages', 0)


def one_run(root: Path, out: Path, iterations: int, domain: int, live: bool,
            scene_hz: float, source: str = 'markers') -> dict:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    run = subprocess.Popen(['bash', str(root / 'scripts' / 'run_swarm.sh'), '--config',
                            str(root / 'configs' / 'smoke.yaml'), '--out', str(out),
                            '--domain-id', str(domain), '--set',
                            f'learning.iterations={iterations}'],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    node = None
    stop = threading.Event()
    counts: dict = {}
    client = None
    if live:
        while not (out / 'experiment.yaml').is_file() and run.poll() is None:
            time.sleep(0.05)
        port = _free_port()
        node = subprocess.Popen([sys.executable, '-m', 'swarm_bringup.live_node', str(out),
                                 '--port', str(port), '--scene-hz', str(scene_hz),
                                 '--source', source],
                                env=dict(env, ROS_DOMAIN_ID=str(domain)),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        client = threading.Thread(target=_client, args=(port, stop, counts), daemon=True)
        client.start()
    run.wait()
    stop.set()
    if node is not None:
        node.send_signal(2)
        node.wait(timeout=30)
    if client is not None:
        client.join(timeout=10)
    log = (out / 'logs' / 'bridge.log').read_text()
    line = [ln for ln in log.splitlines() if '"bridge_summary"' in ln][-1]
    summary = json.loads(line[line.index('{'):])
    return {'rtf': summary['rtf'], 'wall_s': summary['wall_time'],
            'messages': counts.get('messages', 0)}


def engine_run(root: Path, out: Path, engine: str, iterations: int, live: bool,
               scene_hz: float) -> dict:
    """One run of the in-process or batch engine in this process; RTF of its records."""
    from swarm_pso_node.learning import experiment, run_folder
    from swarm_pso_node.learning.results import read_records

    from .live import EngineFeed, view_for_run
    exp = experiment.load(root / 'configs' / 'smoke.yaml', [f'learning.iterations={iterations}'])
    run_folder.write_run(exp, out)
    ctx = multiprocessing.get_context('spawn')
    feed, stop, messages, client = None, ctx.Event(), ctx.Value('l', 0), None
    if live:
        feed = EngineFeed(view_for_run(out, port=0, scene_hz=scene_hz))
        client = ctx.Process(target=_client_process, args=(feed.view.port, stop, messages),
                             daemon=True)
        client.start()
        deadline = time.monotonic() + 30
        while not feed.view.scene.has_sinks() and time.monotonic() < deadline:
            time.sleep(0.05)
    t0 = time.perf_counter()
    try:
        if engine == 'inprocess':
            from sim_bridge.inprocess import run_in_process
            run_in_process(exp, out, feed.on_record if feed else None,
                           on_step=feed.in_process_step if feed else None)
        else:
            from sim_bridge.batch import run_batch
            run_batch([(exp, exp['seed'])], out_dirs=[out], final_physics='batch',
                      on_iteration=(lambda _i, r: feed.on_record(r)) if feed else None,
                      on_step=feed.batch_step(0, exp['arena']['control_period'])
                      if feed else None)
        wall = time.perf_counter() - t0
    finally:
        stop.set()
        if client is not None:
            client.join(timeout=30)
        if feed is not None:
            feed.view.close()
    sim = max(float(r.get('sim_time', 0.0)) for k in range(exp['robots'])
              for r in read_records(out / f'robot_{k}.jsonl'))
    return {'rtf': sim / wall, 'wall_s': wall, 'messages': messages.value}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--reps', type=int, default=3)
    ap.add_argument('--iterations', type=int, default=30)
    ap.add_argument('--scene-hz', type=float, default=10.0)
    ap.add_argument('--source', choices=('markers', 'topics'), default='markers',
                    help="the live node's scene source (live_node --source)")
    ap.add_argument('--domain-id', type=int, default=int(os.environ.get('ROS_DOMAIN_ID', 77)))
    ap.add_argument('--engine', choices=('ros', 'inprocess', 'batch'), default='ros',
                    help='ros (default): run_swarm.sh and the live node; inprocess, batch: '
                         'the engine in this process with live.EngineFeed')
    args = ap.parse_args(argv)
    root = _root()
    rtf: dict[bool, list[float]] = {False: [], True: []}
    with tempfile.TemporaryDirectory(prefix='bench_live_') as tmp:
        if args.engine == 'batch':          # load (or compile) the kernel first
            engine_run(root, Path(tmp) / 'warm', 'batch', 1, False, args.scene_hz)
        for rep in range(args.reps):
            for live in (False, True):
                where = Path(tmp) / f'{rep}_{int(live)}'
                r = (one_run(root, where, args.iterations, args.domain_id, live,
                             args.scene_hz, args.source) if args.engine == 'ros' else
                     engine_run(root, where, args.engine, args.iterations, live,
                                args.scene_hz))
                rtf[live].append(r['rtf'])
                print(f"rep {rep} live={'on ' if live else 'off'} RTF {r['rtf']:6.1f}x  "
                      f"wall {r['wall_s']:5.1f} s  client messages {r['messages']}", flush=True)
    off, on = statistics.median(rtf[False]), statistics.median(rtf[True])
    print(f'median RTF without {off:.1f}x, with the live view {on:.1f}x: '
          f'cost {100 * (1 - on / off):.1f} % (runs: {rtf[False]} / {rtf[True]})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
