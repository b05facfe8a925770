"""The live view's ROS-free parts: the records feed the series, the scene is throttled,
the layout shows what is served, a port in use is one line."""
from __future__ import annotations

import json

import numpy as np
import pytest

from swarm_bringup import live


class FakeView:
    def __init__(self) -> None:
        self.evals, self.swarms, self.logs = [], [], []

    def evaluation(self, *a) -> None:
        self.evals.append(a)

    def swarm(self, *a) -> None:
        self.swarms.append(a)

    def log(self, text, *a, **k) -> None:
        self.logs.append(text)


def test_record_tail_feeds_each_evaluation_and_each_complete_iteration(tmp_path) -> None:
    names = ['robot_0', 'robot_1']
    tail = live.RecordTail(tmp_path, names)
    view = FakeView()

    def write(k, rec, end='\n'):
        with (tmp_path / f'robot_{k}.jsonl').open('a') as f:
            f.write(json.dumps(rec) + end)

    rec = {'type': 'iteration', 'iteration': 0, 'sim_time': 5.0, 'best_estimate': 0.3,
           'fitness_samples': [0.1, 0.2], 'particles': [{'pbest_mean': 0.2}],
           'swarm_diversity': {'euclidean': 4.0, 'pbests': 2}}
    write(0, rec)
    assert tail.poll(view, 12.0) == 1
    assert [e[2] for e in view.evals] == [0.1, 0.2] and view.swarms == []   # robot_1 missing
    write(1, dict(rec, best_estimate=0.4, fitness_samples=[0.3]), end='')   # no newline yet
    assert tail.poll(view, 12.0) == 0
    with (tmp_path / 'robot_1.jsonl').open('a') as f:
        f.write('\n')
    assert tail.poll(view, 12.0) == 1
    assert [e[2] for e in view.evals] == [0.1, 0.2, 0.3]
    assert view.swarms == [(5.0, 0, 0.4, 0.2, 4.0, 12.0)]
    tail.poll(view)
    assert len(view.swarms) == 1        # sent once


@pytest.fixture
def view():
    v = live.LiveView(['robot_0', 'robot_1'], 1.0, 0.06, [0.0, 1.0], 0.1, port=0,
                      scene_hz=10.0)                       # port 0: any free one
    yield v
    v.close()


def test_scene_is_throttled_and_only_built_for_a_listener(view, tmp_path) -> None:
    poses = np.array([[0.1, 0.2, 0.3], [0.0, -0.1, 1.0]])
    assert not view.poses(0.0, poses, now=100.0)           # nobody listens
    view.close()
    v = live.LiveView(['robot_0', 'robot_1'], 1.0, 0.06, [0.0, 1.0], 0.1, port=0,
                      scene_hz=10.0, record=tmp_path / 'live.mcap')   # a recording listens
    try:
        sent = [v.poses(0.01 * i, poses, np.zeros((2, 2)), now=100.0 + 0.01 * i)
                for i in range(100)]
        assert sum(sent) == 10                               # 1 s of wall time at 10 Hz
        v.swarm(1.0, 0, 0.5, 0.3, 2.0, 10.0)
        v.log('hello')
    finally:
        v.close()
    from mcap.reader import make_reader
    with (tmp_path / 'live.mcap').open('rb') as f:
        counts = {}
        for schema, channel, _msg in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts['/live/scene'] == 10 and counts['/live/tf'] == 10
    assert counts['/live/swarm'] == 1 and counts['/live/log'] == 1


def test_a_port_in_use_is_one_line(view) -> None:
    with pytest.raises(live.LiveError) as exc:
        live.LiveView(['robot_0'], 1.0, 0.06, port=view.port)
    text = str(exc.value)
    assert '\n' not in text and f'127.0.0.1:{view.port}' in text and 'in use' in text


def test_the_foxglove_layout_shows_only_what_the_live_view_serves() -> None:
    import json
    import re
    from pathlib import Path

    from swarm_bringup import live
    doc = json.loads((Path(__file__).resolve().parents[2] / 'viz' / 'foxglove_layout.json')
                     .read_text())
    served = set(live.TOPICS.values()) | {live.robot_topic(f'robot_{k}') for k in range(4)}
    used = set()
    for panel in doc['configById'].values():
        used |= set(panel.get('topics', {}))
        used |= {p['value'].split('.')[0] for p in panel.get('paths', [])}
        if 'topicToRender' in panel:
            used.add(panel['topicToRender'])
    assert used - {'/swarm/markers'} <= served, used - served
    assert {'/live/scene', '/live/log', '/live/swarm'} <= used
    # Every plotted field is one the live view writes.
    fields = {p['value'].split('.', 1)[1] for panel in doc['configById'].values()
              for p in panel.get('paths', [])}
    src = (Path(live.__file__)).read_text()
    assert all(re.search(rf"'{f}': '(number|integer|string)'", src) for f in fields), fields
    # The mosaic names only panels that are configured.
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])
    assert sorted(leaves(doc['layout'])) == sorted(doc['configById'])


def test_the_in_process_engine_feeds_the_live_view_through_its_hook(tmp_path) -> None:
    """A short in-process run with ``learner_hook``: the recorded scene holds every robot
    at poses inside the arena, coloured by a learner phase, with its IR rays."""
    from mcap.reader import make_reader
    from pathlib import Path

    from sim_bridge.inprocess import run_in_process
    from swarm_bringup.live_node import view_for_run
    from swarm_pso_node.learning import experiment, run_folder
    root = Path(__file__).resolve().parents[2]
    exp = experiment.load(root / 'configs' / 'smoke.yaml', ['learning.iterations=1'])
    run_folder.write_run(exp, tmp_path)
    view = view_for_run(tmp_path, port=0, scene_hz=1000.0, record=tmp_path / 'live.mcap')
    try:
        run_in_process(exp, tmp_path, max_sim_s=3.0, on_step=live.learner_hook(view))
    finally:
        view.close()
    assert view.scenes_sent > 10
    with (tmp_path / 'live.mcap').open('rb') as f:
        scenes = [(schema, msg.data) for schema, channel, msg in make_reader(f).iter_messages()
                  if channel.topic == '/live/scene']
    assert len(scenes) == view.scenes_sent
    # Decoded from the recorded schema alone (a protobuf FileDescriptorSet).
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    schema = scenes[0][0]
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    Scene = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    phases = set()
    for _schema, data in scenes:
        robots = [e for e in Scene.FromString(data).entities if e.id.startswith('robot_')]
        assert [e.id for e in robots] == ['robot_0', 'robot_1', 'robot_2']
        for e in robots:
            p = e.cylinders[0].pose.position
            assert abs(p.x) < 0.5 and abs(p.y) < 0.5
            assert len(e.lines[0].points) == 2 * 9            # one IR ray per sensor
            phases |= {kv.value for kv in e.metadata if kv.key == 'phase'}
    assert phases and phases <= set(live.PHASE_COLOURS), phases


def _decoder(schema):
    """The protobuf class of a recorded schema, from the schema alone."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def test_the_live_recording_joins_the_bag_in_time_order(tmp_path) -> None:
    """merge_into_bag: the bag keeps its ROS messages and gains the live channels, in
    log-time order, and the scene decodes from the bag's schema alone."""
    import time

    from mcap.reader import make_reader
    from mcap.writer import Writer
    bag = tmp_path / 'bag'
    bag.mkdir()
    t0 = time.time_ns()
    with open(bag / 'bag_0.mcap', 'wb') as f:          # a rosbag2-style bag, one topic
        w = Writer(f)
        w.start(profile='ros2', library='test')
        sid = w.register_schema('std_msgs/msg/String', 'ros2msg', b'string data')
        cid = w.register_channel('/chatter', 'cdr', sid, {'offered_qos_profiles': ''})
        for i in range(5):
            w.add_message(cid, t0 + i * 200_000_000, bytes([i]), t0 + i * 200_000_000, i)
        w.finish()
    v = live.LiveView(['robot_0', 'robot_1'], 1.0, 0.06, [0.0, 1.0], 0.1, port=0,
                      scene_hz=0.0, record=tmp_path / 'live.mcap')
    try:
        for i in range(3):
            v.poses(0.1 * i, np.array([[0.1 * i, 0.0, 0.0], [0.0, -0.1, 1.0]]))
            v.swarm(0.1 * i, i, 0.5)
    finally:
        v.close()
    assert live.merge_into_bag(tmp_path / 'live.mcap', bag) == 3 * 3   # scene, tf, swarm
    with open(bag / 'bag_0.mcap', 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        msgs = list(reader.iter_messages())
    topics = [c.topic for _s, c, _m in msgs]
    assert topics.count('/chatter') == 5 and topics.count('/live/scene') == 3
    times = [m.log_time for _s, _c, m in msgs]
    assert times == sorted(times)
    assert [m.data for _s, c, m in msgs if c.topic == '/chatter'] == [bytes([i]) for i in range(5)]
    scenes = [(s, m) for s, c, m in msgs if c.topic == '/live/scene']
    Scene = _decoder(scenes[0][0])
    xs = []
    for _s, m in scenes:
        robot = [e for e in Scene.FromString(m.data).entities if e.id == 'robot_0'][0]
        xs.append(round(robot.cylinders[0].pose.position.x, 9))
    assert xs == [0.0, 0.1, 0.2]
