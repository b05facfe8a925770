"""The live view of the engines that run in one process (in-process and batch): a client
speaking the Foxglove WebSocket protocol (test_live_view.foxglove_client) decodes the
scene from its advertised schema alone, and the robots' poses match the engine's own
poses of that step (recorded by the same per-step hook that feeds the view); through
``run_swarm.sh --engine inprocess|batch --live PORT`` the same channels are served."""
from __future__ import annotations

import asyncio
import json
import math
import socket
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from test_live_view import _free_port, _listening, _wait, decoder, foxglove_client
from test_run_swarm import _finish, _kill_launchers, _launch  # noqa: F401 (fixture)

ROOT = Path(__file__).resolve().parents[2]
PERIOD = 0.128            # the smoke run's control period (s)
MAX_SPEED = 0.3           # khepera3 (m/s): how far a robot moves in one step, bound


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def _smoke(tmp_path: Path, *sets: str) -> dict:
    from swarm_pso_node.learning import experiment, run_folder
    exp = experiment.load(ROOT / 'configs' / 'smoke.yaml', list(sets))
    run_folder.write_run(exp, tmp_path)
    return exp


def _watch(run: Any, view: Any, want: int = 20) -> dict[str, Any]:
    """A client subscribed to the scene and /live/swarm while ``run()`` runs here."""
    got: dict[str, Any] = {}
    finished = threading.Event()
    client = threading.Thread(target=lambda: got.update(asyncio.run(foxglove_client(
        f'ws://127.0.0.1:{view.port}', want, '/live/swarm', time.monotonic() + 240,
        finished.is_set))), daemon=True)
    client.start()
    try:
        # Subscribed before the run starts: every scene of the run reaches the client.
        assert _wait(lambda: view.scene.has_sinks() or not client.is_alive(), 60)
        assert client.is_alive(), got
        run()
    finally:
        finished.set()
        client.join(timeout=120)
        view.close()
    return got


def _check_scenes(got: dict[str, Any], poses: dict[int, np.ndarray], names: list[str]) -> int:
    """Every scene's robots at the engine's poses of the nearest recorded step (within one
    control step); returns how many scenes were checked."""
    Scene = decoder(got['channels']['/live/scene'])
    assert len(got['scene']) >= 20, len(got['scene'])
    stamps = sorted(poses)
    for payload in got['scene']:
        upd = Scene.FromString(payload)
        robots = {e.id: e for e in upd.entities if e.id.startswith('robot_')}
        assert sorted(robots) == names
        assert any(e.id == 'arena' and e.lines for e in upd.entities)
        t = robots[names[0]].timestamp.seconds * 1_000_000_000 + robots[names[0]].timestamp.nanos
        near = min(stamps, key=lambda s: abs(s - t))
        assert abs(near - t) <= PERIOD * 1e9 + 1, (t, near)
        bound = 1e-9 if near == t else MAX_SPEED * PERIOD + 1e-9
        for k, name in enumerate(names):
            x, y, th = poses[near][k]
            e = robots[name]
            body = e.cylinders[0].pose.position
            assert math.hypot(body.x - x, body.y - y) <= bound, (name, t, near)
            assert e.texts[0].text == name and len(e.arrows) == 1
            if near == t:
                q = e.arrows[0].pose.orientation
                assert abs(math.remainder(2 * math.atan2(q.z, q.w) - th, math.tau)) < 1e-6
    series = [json.loads(p) for p in got['series']]
    assert series and all({'sim_time', 'iteration'} <= set(s) for s in series)
    assert any('best_estimate' in s and 'diversity' in s for s in series)
    return len(got['scene'])


def test_a_client_sees_an_in_process_run_at_the_engine_poses(tmp_path) -> None:
    from sim_bridge.inprocess import run_in_process
    from swarm_bringup.live import EngineFeed, view_for_run
    exp = _smoke(tmp_path, 'learning.iterations=4')
    view = view_for_run(tmp_path, port=0, scene_hz=50.0)
    feed = EngineFeed(view)
    poses: dict[int, np.ndarray] = {}

    def on_step(t: float, p: np.ndarray, prox: np.ndarray, learners: list) -> None:
        poses[_ns(t)] = np.array(p, dtype=float)       # the engine's own record
        feed.in_process_step(t, p, prox, learners)
        # Scenes are throttled in wall time: at least 1 ms per step, so that a run that is
        # fast on a quiet machine still spans enough scene periods for the count below.
        time.sleep(0.001)

    got = _watch(lambda: run_in_process(exp, tmp_path, feed.on_record, on_step=on_step), view)
    assert {'/live/scene', '/live/tf', '/live/swarm', '/live/log', '/live/robot_0'} \
        <= set(got['channels'])
    assert _check_scenes(got, poses, ['robot_0', 'robot_1', 'robot_2']) >= 20
    # The in-process scene has the IR rays (one per sensor) and the learners' phases.
    Scene = decoder(got['channels']['/live/scene'])
    robot = [e for e in Scene.FromString(got['scene'][-1]).entities if e.id == 'robot_0'][0]
    assert len(robot.lines[0].points) == 2 * 9
    assert {kv.value for kv in robot.metadata if kv.key == 'phase'} != {''}


@pytest.mark.parametrize('backend', ['numba', 'numpy'])
def test_a_client_sees_a_batch_run_at_the_engine_poses(tmp_path, backend) -> None:
    from sim_bridge.batch import run_batch
    from swarm_bringup.live import EngineFeed, view_for_run
    exp = _smoke(tmp_path, 'learning.iterations=4', f'batch.backend={backend}')
    # Every hook call is sent (0 Hz: no throttle): the compiled engine calls it every
    # ON_STEP_CHUNK steps, too seldom for a wall-clock throttle in a short run.
    view = view_for_run(tmp_path, port=0, scene_hz=0.0)
    feed = EngineFeed(view)
    hook = feed.batch_step(0, PERIOD)
    poses: dict[int, np.ndarray] = {}

    def on_step(step: int, world: Any, members: list, runs: list) -> None:
        poses[_ns(step * PERIOD)] = world.poses[:3].copy()     # the engine's own record
        hook(step, world, members, runs)

    got = _watch(lambda: run_batch([(exp, exp['seed'])], out_dirs=[tmp_path],
                                   final_physics='batch', on_step=on_step,
                                   on_iteration=lambda _i, r: feed.on_record(r)), view)
    assert _check_scenes(got, poses, ['robot_0', 'robot_1', 'robot_2']) >= 20


def test_watching_a_batch_run_changes_none_of_its_records(tmp_path) -> None:
    """The hook splits the compiled calls into chunks: the records are the same."""
    from sim_bridge.batch import run_batch
    exp = _smoke(tmp_path, 'learning.iterations=2', 'batch.backend=numba')
    calls = []
    plain = run_batch([(exp, exp['seed'])], final_physics='batch')[0]
    watched = run_batch([(exp, exp['seed'])], final_physics='batch',
                        on_step=lambda step, *_: calls.append(step))[0]
    assert len(calls) > 10
    strip = [[{k: v for k, v in r.items() if k != 'wall_time'} for r in rs]
             for rs in plain.records]
    assert strip == [[{k: v for k, v in r.items() if k != 'wall_time'} for r in rs]
                     for rs in watched.records]
    with pytest.raises(ValueError, match='workers=1'):
        run_batch([(exp, 1), (exp, 2)], workers=2, on_step=lambda *_: None)


async def _client_of_launch(port: int, run: subprocess.Popen, want: int) -> dict[str, Any]:
    deadline = time.monotonic() + 240
    while not _listening(port):
        assert run.poll() is None and time.monotonic() < deadline, 'the live view never served'
        await asyncio.sleep(0.05)
    return await foxglove_client(f'ws://127.0.0.1:{port}', want, '/live/robot_0', deadline,
                                 lambda: run.poll() is not None)


@pytest.mark.parametrize('engine', ['inprocess', 'batch'])
def test_run_swarm_live_serves_the_in_process_engines(tmp_path, ros_env, engine) -> None:
    out = tmp_path / 'run'
    port = _free_port()
    run = _launch(out, ros_env, '--engine', engine, '--live', str(port),
                  '--set', 'learning.iterations=30')
    got = asyncio.run(_client_of_launch(port, run, 3))
    log = _finish(run)
    assert run.returncode == 0, log
    assert f'live view: ws://127.0.0.1:{port}' in log
    assert {'/live/scene', '/live/swarm', '/live/log', '/live/robot_2'} <= set(got['channels'])
    Scene = decoder(got['channels']['/live/scene'])
    assert got['scene'], 'no scene'        # throttled to 10 Hz wall: a short run sends few
    for payload in got['scene']:
        robots = [e for e in Scene.FromString(payload).entities if e.id.startswith('robot_')]
        assert [e.id for e in robots] == ['robot_0', 'robot_1', 'robot_2']
        assert all(abs(e.cylinders[0].pose.position.x) < 0.5 for e in robots)
    series = [json.loads(p) for p in got['series']]
    assert series and all('fitness' in s and 'iteration' in s for s in series)


def test_run_swarm_live_on_a_port_in_use_is_one_line(tmp_path, ros_env) -> None:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        run = _launch(tmp_path / 'run', ros_env, '--engine', 'inprocess', '--live', str(port))
        log = _finish(run)
    assert run.returncode == 2
    lines = log.strip().splitlines()
    assert len(lines) == 1 and f'127.0.0.1:{port}' in lines[0] and 'in use' in lines[0], log
