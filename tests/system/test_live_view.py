"""The live view in Foxglove: a client written from the Foxglove WebSocket protocol
(subprotocol foxglove.sdk.v1; JSON serverInfo/advertise/subscribe, binary message frames:
opcode 1, uint32 subscription id, uint64 log time, payload) connects to the live node of
a ros-engine smoke run, decodes the scene from its advertised protobuf schema alone and
checks the robots' poses against /tracking/poses; a port in use fails with one line."""
from __future__ import annotations

import asyncio
import base64
import json
import math
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from test_run_swarm import _Pause, _env, _finish, _kill_launchers, _launch  # noqa: F401 (fixture)

import helpers

ROOT = Path(__file__).resolve().parents[2]
PERIOD = 0.128            # the smoke run's control period (s)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def decoder(channel: dict[str, Any]) -> Any:
    """The protobuf message class of an advertised channel, from its schema alone."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    assert channel['encoding'] == 'protobuf' and channel['schemaEncoding'] == 'protobuf'
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel['schema']))
    pool = descriptor_pool.DescriptorPool()
    for fd in fds.file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel['schemaName']))


async def foxglove_client(url: str, want_scene: int, series: str, deadline: float,
                          done: Any, on_subscribed: Any = lambda: None) -> dict[str, Any]:
    import websockets
    got: dict[str, Any] = {'info': None, 'channels': {}, 'scene': [], 'series': []}
    async with websockets.connect(url, subprotocols=['foxglove.sdk.v1'],
                                  max_size=None) as ws:
        assert ws.subprotocol == 'foxglove.sdk.v1'
        subscribed = False
        while time.monotonic() < deadline:
            try:
                frame = await asyncio.wait_for(ws.recv(), 1.0)
            except asyncio.TimeoutError:
                frame = None
            except websockets.ConnectionClosed:       # the run (and its server) ended
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg['op'] == 'serverInfo':
                    got['info'] = msg
                elif msg['op'] == 'advertise':
                    for c in msg['channels']:
                        got['channels'][c['topic']] = c
            elif isinstance(frame, bytes):
                op, sub_id, log_time = struct.unpack_from('<BIQ', frame)
                assert op == 1
                (got['scene'] if sub_id == 1 else got['series']).append(frame[13:])
            chans = got['channels']
            if not subscribed and '/live/scene' in chans and series in chans:
                await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                    {'id': 1, 'channelId': chans['/live/scene']['id']},
                    {'id': 2, 'channelId': chans[series]['id']}]}))
                subscribed = True
                on_subscribed()
            if len(got['scene']) >= want_scene and got['series'] and done():
                break
    return got


@pytest.mark.parametrize('source', ['markers', 'topics'])
def test_foxglove_client_sees_the_scene_of_a_smoke_run(tmp_path, ros_env, rclpy_context,
                                                       source):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from swarm_msgs.msg import TrackedPoses

    from swarm_pso_node.ros import qos
    out = tmp_path / 'run'
    port = _free_port()
    # Held paused until the client has subscribed (scenes come only from steps, and a quiet
    # machine steps six smoke iterations in ~2-3 wall seconds): the 30 iterations then send
    # far more than 20 scenes after it, however long discovery takes.
    run = _launch(out, ros_env, '--set', 'learning.iterations=30',
                  '--set', 'bridge.start_paused=true')
    assert _wait(lambda: (out / 'experiment.yaml').is_file(), 120)
    live = subprocess.Popen(helpers.python_argv('-m', 'swarm_bringup.live_node', str(out),
                                                '--port', str(port), '--scene-hz', '30',
                                                '--source', source),
                            env=_env(ros_env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    node = Node('live_test_observer', context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    tracked: dict[int, dict[str, tuple[float, float, float]]] = {}
    poses = node.create_subscription(
        TrackedPoses, qos.TRACKING, lambda m: tracked.__setitem__(
            m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
            {p.name: (p.x, p.y, p.theta) for p in m.poses}),
        # Deep, unlike the learners' depth 2: under load the observer must not drop the
        # poses a scene is checked against.
        QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                   reliability=ReliabilityPolicy.RELIABLE))
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05)
                                               for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    pause = None
    try:
        assert _wait(lambda: _listening(port) or live.poll() is not None, 60) and live.poll() is None
        # The observer hears every pose from the first step on.
        assert _wait(lambda: poses.get_publisher_count() >= 1, 120), 'no /tracking/poses publisher'
        pause = _Pause(rclpy_context, out)
        got = asyncio.run(foxglove_client(f'ws://127.0.0.1:{port}', 20, '/live/swarm',
                                          time.monotonic() + 240,
                                          lambda: run.poll() is not None,
                                          on_subscribed=lambda: pause(False)))
    finally:
        if pause is not None:
            pause.close()
        stop.set()
        spinner.join(timeout=10)
        ex.shutdown()
        node.destroy_node()
        if live.poll() is None:
            live.send_signal(2)
        log = live.communicate(timeout=30)[0]
    _finish(run)
    assert live.returncode == 0, log
    assert got['info'] is not None and got['info']['name']
    topics = set(got['channels'])
    assert {'/live/scene', '/live/tf', '/live/swarm', '/live/log',
            '/live/robot_0', '/live/robot_2'} <= topics, topics
    Scene = decoder(got['channels']['/live/scene'])
    assert len(got['scene']) >= 20, len(got['scene'])
    matched = 0
    for payload in got['scene']:
        upd = Scene.FromString(payload)
        robots = {e.id: e for e in upd.entities if e.id.startswith('robot_')}
        assert sorted(robots) == ['robot_0', 'robot_1', 'robot_2']
        assert any(e.id == 'arena' and e.lines for e in upd.entities)
        t = robots['robot_0'].timestamp.seconds * 1_000_000_000 + robots['robot_0'].timestamp.nanos
        # The tracked poses closest in time: within one control step.
        near = min(tracked, key=lambda s: abs(s - t), default=None)
        if near is None or abs(near - t) > PERIOD * 1e9 + 1:
            continue
        for name, e in robots.items():
            x, y, th = tracked[near][name]
            body = e.cylinders[0].pose
            step = 0.0 if near == t else 0.5 * PERIOD      # max_speed 0.3 m/s x period, bound
            assert math.hypot(body.position.x - x, body.position.y - y) <= step + 1e-9
            assert e.texts[0].text == name and len(e.arrows) == 1
            q = e.arrows[0].pose.orientation
            if near == t:
                assert abs(math.remainder(2 * math.atan2(q.z, q.w) - th, math.tau)) < 1e-6
        matched += 1
    assert matched >= 20, (matched, len(got['scene']), len(tracked))
    series = [json.loads(p) for p in got['series']]
    assert series and all({'sim_time', 'iteration'} <= set(s) for s in series)
    assert any('best_estimate' in s for s in series)


def _wait(pred: Any, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > end:
            return pred()
        time.sleep(0.2)
    return True


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(('127.0.0.1', port)) == 0


def test_live_on_a_port_in_use_fails_with_one_line(tmp_path):
    from swarm_pso_node.learning import experiment, run_folder
    run_folder.write_run(experiment.load(ROOT / 'configs' / 'smoke.yaml'), tmp_path)
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        proc = subprocess.run([sys.executable, '-m', 'swarm_bringup.live_node', str(tmp_path),
                               '--port', str(port)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f'127.0.0.1:{port}' in lines[0] and 'in use' in lines[0], \
        proc.stderr


def test_the_recorded_bag_holds_the_markers_and_the_live_scene(tmp_path, ros_env):
    """run_swarm.sh --record --live: the bag holds /swarm/markers (the recorder subscribes
    to the contract) and the live view's channels (merged in at the end, no live.mcap
    left), so Foxglove replays the run from the one bag with the same layout. Every
    recorded MarkerArray decodes from the bag's ros2msg schema alone, and every scene
    from its protobuf schema alone, one robot entity per robot inside the arena."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = tmp_path / 'run'
    port = _free_port()
    log = _finish(_launch(out, ros_env, '--set', 'learning.iterations=6', '--record',
                          '--live', str(port)))
    assert 'live-view messages (/live/*) added to' in log, log
    assert not (out / 'live.mcap').exists()
    arrays, scenes, topics = [], [], set()
    with open(out / 'bag' / 'bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, msg in reader.iter_decoded_messages(topics=['/swarm/markers']):
            assert schema.name == 'visualization_msgs/msg/MarkerArray'
            arrays.append(msg)
        stream.seek(0)
        for schema, channel, msg in make_reader(stream).iter_messages():
            topics.add(channel.topic)
            if channel.topic == '/live/scene':
                scenes.append((schema, msg.data))
    assert arrays, 'no /swarm/markers in the bag'
    for arr in arrays:
        arrows = [m for m in arr.markers if m.ns == 'robots']
        assert sorted(m.id for m in arrows) == [0, 1, 2]
        assert all(abs(m.pose.position.x) < 0.5 and abs(m.pose.position.y) < 0.5 for m in arrows)
    assert {'/live/scene', '/live/tf', '/live/swarm', '/tracking/poses'} <= topics, topics
    assert scenes, 'no /live/scene in the bag'
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(scenes[0][0].data).file:
        pool.Add(fd)
    Scene = message_factory.GetMessageClass(pool.FindMessageTypeByName(scenes[0][0].name))
    for _schema, data in scenes:
        robots = [e for e in Scene.FromString(data).entities if e.id.startswith('robot_')]
        assert [e.id for e in robots] == ['robot_0', 'robot_1', 'robot_2']
        assert all(abs(e.cylinders[0].pose.position.x) < 0.5 for e in robots)
    # scripts/ros2 bag play replays the ROS topics and passes over the Foxglove ones.
    info = subprocess.run(helpers.python_argv('-m', 'swarm_bringup.ros2cli', 'bag', 'info',
                                              str(out / 'bag')),
                          env=_env(ros_env), capture_output=True, text=True, timeout=120)
    assert info.returncode == 0 and '/live/scene' in info.stdout, info.stderr
