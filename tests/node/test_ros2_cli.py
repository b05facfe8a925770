"""scripts/ros2 against nodes in other processes and in this one.

topic list/info/echo/hz against a publisher process, topic pub, node, param and service
against a node of this test, bag record/info/play against a publisher and a subscriber;
bad input is a one-line error. ``scripts/topic`` is an alias of ``scripts/ros2 topic``.
"""

from __future__ import annotations

import re
import subprocess
import threading
import time
from pathlib import Path
from typing import Any, Iterator

import pytest
import yaml

import helpers

TOPIC = '/tool_test/proximity'
TYPE = 'swarm_msgs/msg/Proximity'
RATE_HZ = 10.0


def ros2(env: dict[str, str], *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    """Run scripts/ros2 (the real wrapper, env.sh included) and capture its output."""
    return subprocess.run([str(helpers.SCRIPTS_DIR / 'ros2'), *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


def run_tool(env: dict[str, str], *args: str,
             timeout: float = 60.0) -> subprocess.CompletedProcess:
    return ros2(env, 'topic', *args, timeout=timeout)


@pytest.fixture
def tool_env(ros_env: dict[str, str]) -> Iterator[dict[str, str]]:
    """The session environment with a DDS domain of this test's own.

    In the session's domain, participants of earlier tests' processes can linger in the
    discovery caches for a while (their topics were listed, this test's was not yet).
    """
    domain_id, lock = helpers.allocate_domain_id()
    try:
        yield dict(ros_env, ROS_DOMAIN_ID=str(domain_id))
    finally:
        lock.close()


@pytest.fixture
def publisher(ros_process: Any, tool_env: dict[str, str]) -> helpers.RosProcess:
    proc = ros_process(helpers.python_argv(helpers.TESTS_DIR / 'publisher.py',
                                           '--pub', f'{TOPIC}={TYPE}',
                                           '--rate', str(RATE_HZ)), name='publisher',
                       env={'ROS_DOMAIN_ID': tool_env['ROS_DOMAIN_ID']})
    proc.wait_for_output('^ready$')
    return proc


def test_list_info_echo_hz(publisher: helpers.RosProcess, tool_env: dict[str, str]) -> None:
    ros_env = tool_env
    # Discovery takes what it takes on a loaded machine: list until the topic shows up.
    deadline = time.monotonic() + 90
    while True:
        listed = run_tool(ros_env, 'list', '-t', '--spin-time', '2')
        assert listed.returncode == 0, listed.stderr
        if f'{TOPIC} [{TYPE}]' in listed.stdout.splitlines() or time.monotonic() > deadline:
            break
    assert f'{TOPIC} [{TYPE}]' in listed.stdout.splitlines(), listed.stdout

    info = run_tool(ros_env, 'info', TOPIC, '-v')
    assert info.returncode == 0, info.stderr
    assert f'Type: {TYPE}' in info.stdout
    assert 'Publisher count: 1' in info.stdout
    assert 'Reliability: RELIABLE' in info.stdout

    echo = run_tool(ros_env, 'echo', TOPIC, '--once', '--timeout', '20', '--duration', '30')
    assert echo.returncode == 0, echo.stderr
    assert echo.stdout.rstrip().endswith('---'), echo.stdout
    document = yaml.safe_load(echo.stdout.split('---')[0])
    expected = helpers.fill_message(helpers.import_message(TYPE), 1)
    assert document['robot'] == expected.robot
    assert document['values'] == list(expected.values)
    assert document['header']['stamp']['sec'] == expected.header.stamp.sec

    field = run_tool(ros_env, 'echo', TOPIC, '--count', '2', '--field', 'robot',
                     '--duration', '30')
    assert field.returncode == 0, field.stderr
    assert field.stdout.split() == [expected.robot, '---', expected.robot, '---']

    hz = run_tool(ros_env, 'hz', TOPIC, '--duration', '4', '--timeout', '20')
    assert hz.returncode == 0, hz.stderr
    rates = [float(r) for r in re.findall(r'average rate: ([0-9.]+)', hz.stdout)]
    assert rates, hz.stdout
    # Loose on purpose: a loaded 2-core machine delays callbacks; only the order matters.
    assert 0.5 * RATE_HZ <= rates[-1] <= 1.5 * RATE_HZ, hz.stdout


@pytest.mark.parametrize('args, message', [
    (('echo', 'bad//name'), 'invalid topic name'),
    (('echo', '/tool_test/absent', '--timeout', '1'), 'did not appear'),
    (('hz', '/tool_test/absent', '--timeout', '1'), 'did not appear'),
    (('info', '/tool_test/absent', '--timeout', '1', '--spin-time', '0'), 'did not appear'),
    (('echo', '/x', 'not_a_type'), 'invalid message type'),
    (('echo', '/x', 'no_such_pkg/msg/Thing'), 'cannot import'),
    (('echo', '/x', '--count', 'zero'), 'not an integer'),
])
def test_bad_input_is_a_clear_error(ros_env: dict[str, str], args: tuple[str, ...],
                                    message: str) -> None:
    result = run_tool(ros_env, *args)
    assert result.returncode != 0
    assert message in result.stderr
    assert 'Traceback' not in result.stderr


COMMANDS = {'topic': ['list', 'info', 'echo', 'hz', 'pub'], 'node': ['list', 'info'],
            'param': ['list', 'get', 'set'], 'service': ['list', 'type', 'call'],
            'bag': ['record', 'info', 'play'], 'bridge': ['pause', 'resume', 'reset']}


def test_help_on_every_verb_and_command(ros_env: dict[str, str]) -> None:
    top = ros2(ros_env, '--help')
    assert top.returncode == 0 and all(verb in top.stdout for verb in COMMANDS), top.stdout
    for verb, commands in COMMANDS.items():
        for command in [[], *[[c] for c in commands]]:
            result = ros2(ros_env, verb, *command, '--help')
            assert result.returncode == 0, result.stderr
            assert result.stdout.startswith(' '.join(['usage: ros2', verb, *command])), \
                result.stdout
    bad = ros2(ros_env, 'launch')
    assert bad.returncode == 2 and "unknown verb 'launch'" in bad.stderr


def test_bridge_control_with_an_unusable_key_file_is_one_line(ros_env: dict[str, str],
                                                              tmp_path: Path) -> None:
    from swarm_pso_node import keyring
    paths = keyring.write_all(tmp_path, keyring.generate(1))
    for path, message in ((tmp_path / 'absent.keys', 'No such file'),
                          (paths['robot_0'], 'no operator key')):     # a learner's file
        result = ros2(ros_env, 'bridge', 'pause', '--keys', str(path), '--timeout', '1')
        assert result.returncode == 1, result.stdout + result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and lines[0].startswith(
            'ros2 bridge: error:'), result.stderr
    bag = ros2(ros_env, 'bag', 'record', '-a', '--operator-keys', str(paths['operator']))
    assert bag.returncode == 1 and '--operator-keys is for --start-swarm' in bag.stderr


def test_scripts_topic_is_an_alias(ros_env: dict[str, str]) -> None:
    result = subprocess.run([str(helpers.SCRIPTS_DIR / 'topic'), 'pub', '--help'],
                            env=ros_env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.startswith('usage: ros2 topic pub')


# --------------------------------------------------------------------------------------
# topic pub, node, param, service: against nodes of this test
# --------------------------------------------------------------------------------------


def _spin_in_thread(executor: Any) -> threading.Thread:
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    return thread


def test_topic_pub_reaches_a_subscriber(rclpy_context: Any, ros_env: dict[str, str]) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    node = Node('pub_test_listener', context=rclpy_context)
    received: list[str] = []
    node.create_subscription(String, '/cli_test/chatter', lambda m: received.append(m.data),
                             10)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    # --times waits for a matching subscription (-w 1), so no message is lost to discovery.
    proc = subprocess.Popen([str(helpers.SCRIPTS_DIR / 'ros2'), 'topic', 'pub',
                             '/cli_test/chatter', 'std_msgs/msg/String', '{data: hello}',
                             '--times', '3', '-r', '10', '--timeout', '60'],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert helpers.spin_until(executor, lambda: len(received) >= 3, timeout=90)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 0, err
    assert received == ['hello'] * 3
    assert out.splitlines()[0] == 'publisher: beginning loop'
    assert "publishing #1: std_msgs.msg.String(data='hello')" in out
    assert "publishing #3: std_msgs.msg.String(data='hello')" in out


def test_bridge_control_waits_while_two_nodes_serve_it(tool_env: dict[str, str]) -> None:
    """Two servers of /bridge/pause (another run on the domain): the first answer would
    win, so the verb fails naming both; once one has left, it calls the other."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from swarm_msgs.srv import Pause

    def on_pause(request: Any, response: Any) -> Any:
        response.success, response.message = True, f'paused={request.data} (fake bridge)'
        return response

    context = Context()
    rclpy.init(context=context, domain_id=int(tool_env['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    nodes = [Node(name, namespace='/cli_test', context=context)
             for name in ('bridge_a', 'bridge_b')]
    for node in nodes:
        node.create_service(Pause, '/bridge/pause', on_pause)
        executor.add_node(node)
    thread = _spin_in_thread(executor)
    try:
        two = ros2(tool_env, 'bridge', 'pause', '--timeout', '5')
        assert two.returncode == 1, two.stdout + two.stderr
        assert "2 nodes serve '/bridge/pause'" in two.stderr, two.stderr
        assert '/cli_test/bridge_a, /cli_test/bridge_b' in two.stderr, two.stderr
        executor.remove_node(nodes[1])
        nodes.pop().destroy_node()
        one = ros2(tool_env, 'bridge', 'pause', '--timeout', '60')
        assert one.returncode == 0 and 'paused=True (fake bridge)' in one.stdout, \
            one.stdout + one.stderr
    finally:
        executor.shutdown()
        thread.join(timeout=10)
        for node in nodes:
            node.destroy_node()
        context.try_shutdown()


@pytest.fixture
def target(rclpy_context: Any) -> Iterator[dict[str, Any]]:
    """A node /cli_test/cli_target with parameters, a Trigger and a SetBool service,
    spun in a thread; and /cli_test/silent, which has parameter services but is never
    spun (like the learner's wait loop)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_srvs.srv import SetBool, Trigger

    state: dict[str, Any] = {'enabled': None, 'triggered': 0}
    node = Node('cli_target', namespace='/cli_test', context=rclpy_context)
    node.declare_parameter('answer', 42)
    node.declare_parameter('gain', 0.5)
    node.declare_parameter('label', 'swarm')
    node.declare_parameter('weights', [1.0, 2.5])

    def on_trigger(request: Any, response: Any) -> Any:
        state['triggered'] += 1
        response.success, response.message = True, 'triggered'
        return response

    def on_enable(request: Any, response: Any) -> Any:
        state['enabled'] = request.data
        response.success, response.message = True, f'enabled={request.data}'
        return response

    node.create_service(Trigger, '/cli_test/trigger', on_trigger)
    node.create_service(SetBool, '/cli_test/enable', on_enable)
    silent = Node('silent', namespace='/cli_test', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    thread = _spin_in_thread(executor)
    state['node'] = node
    try:
        yield state
    finally:
        executor.shutdown()
        thread.join(timeout=10)
        node.destroy_node()
        silent.destroy_node()


def _until(env: dict[str, str], args: tuple[str, ...], needle: str,
           deadline_s: float = 90) -> subprocess.CompletedProcess:
    """Run ``ros2 *args`` until its output contains ``needle`` (discovery takes what it
    takes on a loaded machine) or the deadline passes."""
    deadline = time.monotonic() + deadline_s
    while True:
        result = ros2(env, *args)
        if needle in result.stdout or time.monotonic() > deadline:
            return result


def test_node_param_and_service_verbs(target: dict[str, Any], ros_env: dict[str, str]) -> None:
    listed = _until(ros_env, ('node', 'list'), '/cli_test/cli_target')
    assert '/cli_test/cli_target' in listed.stdout.splitlines(), listed.stdout
    assert not any(line.startswith('/_') for line in listed.stdout.splitlines())

    info = _until(ros_env, ('node', 'info', '/cli_test/cli_target', '--timeout', '30'),
                  '/cli_test/trigger: std_srvs/srv/Trigger')
    lines = info.stdout.splitlines()
    assert lines[0] == '/cli_test/cli_target', info.stdout
    assert '  Service Servers:' in lines and '  Publishers:' in lines
    assert '    /cli_test/trigger: std_srvs/srv/Trigger' in lines
    assert '    /cli_test/cli_target/get_parameters: rcl_interfaces/srv/GetParameters' in lines

    params = ros2(ros_env, 'param', 'list', '/cli_test/cli_target', '--timeout', '30')
    assert params.returncode == 0, params.stderr
    assert {'  answer', '  gain', '  label', '  weights', '  use_sim_time'} <= set(
        params.stdout.splitlines()), params.stdout
    typed = ros2(ros_env, 'param', 'list', '/cli_test/cli_target', '-t', '--timeout', '30')
    assert '  gain (type: double)' in typed.stdout.splitlines(), typed.stdout

    for name, expected in (('answer', 'Integer value is: 42'), ('gain', 'Double value is: 0.5'),
                           ('label', 'String value is: swarm'),
                           ('weights', 'Double values are: [1.0, 2.5]')):
        got = ros2(ros_env, 'param', 'get', '/cli_test/cli_target', name, '--timeout', '30')
        assert got.returncode == 0 and got.stdout.strip() == expected, (got.stdout, got.stderr)
    hidden = ros2(ros_env, 'param', 'get', '/cli_test/cli_target', 'answer', '--hide-type')
    assert hidden.stdout.strip() == '42'

    changed = ros2(ros_env, 'param', 'set', '/cli_test/cli_target', 'gain', '0.75',
                   '--timeout', '30')
    assert changed.returncode == 0 and changed.stdout.strip() == 'Set parameter successful'
    assert target['node'].get_parameter('gain').value == 0.75
    wrong = ros2(ros_env, 'param', 'set', '/cli_test/cli_target', 'gain', 'text')
    assert wrong.returncode == 1 and wrong.stderr.startswith('Setting parameter failed')
    assert target['node'].get_parameter('gain').value == 0.75

    # A node that exists and has parameter services, but nothing serves them.
    silent = ros2(ros_env, 'param', 'get', '/cli_test/silent', 'use_sim_time',
                  '--timeout', '3')
    assert silent.returncode == 1
    assert silent.stderr.strip().endswith('(its loop does not serve parameter services)')
    assert len(silent.stderr.strip().splitlines()) == 1 and 'Traceback' not in silent.stderr
    absent = ros2(ros_env, 'param', 'get', '/cli_test/absent', 'x', '--timeout', '1')
    assert absent.returncode == 1 and "node '/cli_test/absent' not found" in absent.stderr

    services = _until(ros_env, ('service', 'list', '-t'), '/cli_test/enable')
    assert '/cli_test/trigger [std_srvs/srv/Trigger]' in services.stdout.splitlines()
    assert '/cli_test/enable [std_srvs/srv/SetBool]' in services.stdout.splitlines()
    kind = ros2(ros_env, 'service', 'type', '/cli_test/enable')
    assert kind.stdout.strip() == 'std_srvs/srv/SetBool'

    called = ros2(ros_env, 'service', 'call', '/cli_test/trigger', 'std_srvs/srv/Trigger',
                  '--timeout', '30')
    assert called.returncode == 0, called.stderr
    assert 'requester: making request: std_srvs.srv.Trigger_Request()' in called.stdout
    assert "std_srvs.srv.Trigger_Response(success=True, message='triggered')" in called.stdout
    assert target['triggered'] == 1
    enabled = ros2(ros_env, 'service', 'call', '/cli_test/enable', 'std_srvs/srv/SetBool',
                   '{data: true}', '--timeout', '30')
    assert enabled.returncode == 0, enabled.stderr
    assert 'std_srvs.srv.SetBool_Request(data=True)' in enabled.stdout
    assert "message='enabled=True'" in enabled.stdout
    assert target['enabled'] is True
    bad = ros2(ros_env, 'service', 'call', '/cli_test/enable', 'std_srvs/srv/SetBool',
               '{nope: 1}')
    assert bad.returncode == 1 and "has no field 'nope'" in bad.stderr


# --------------------------------------------------------------------------------------
# bag record / info / play
# --------------------------------------------------------------------------------------

BAG_TOPICS = {'/bag_test/proximity': 'swarm_msgs/msg/Proximity',
              '/bag_test/status': 'swarm_msgs/msg/LearnerStatus'}


def _decoded(bag: Path) -> dict[str, list[Any]]:
    """Every message of a bag decoded from its schemas alone (mcap_ros2, no rclpy), as
    Foxglove would read it."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out: dict[str, list[Any]] = {}
    for file in sorted(bag.glob('*.mcap')):
        with open(file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, _, msg in reader.iter_decoded_messages():
                assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
                out.setdefault(channel.topic, []).append((schema.name, msg))
    return out


def test_bag_record_info_and_schemas(ros_process: Any, tool_env: dict[str, str],
                                     tmp_path: Path) -> None:
    pubs = [a for t, ty in BAG_TOPICS.items() for a in ('--pub', f'{t}={ty}')]
    env = {'ROS_DOMAIN_ID': tool_env['ROS_DOMAIN_ID']}
    publisher = ros_process(helpers.python_argv(helpers.TESTS_DIR / 'publisher.py', *pubs,
                                                '--rate', '20'), name='bag_pub', env=env)
    publisher.wait_for_output('^ready$')
    bag = tmp_path / 'bag'
    recorder = ros_process([str(helpers.SCRIPTS_DIR / 'ros2'), 'bag', 'record',
                            *BAG_TOPICS, '-o', str(bag)], name='recorder', env=env)
    for topic in BAG_TOPICS:
        recorder.wait_for_output(f"Subscribed to topic '{topic}'", timeout=90)
    time.sleep(3.0)     # 20 Hz: ~60 messages per topic; the checks need 5
    assert recorder.stop() == 0
    assert re.search(r'Recorded \d+ messages', recorder.log_path.read_text())

    info = run_tool_bag(tool_env, 'info', str(bag))
    assert info.returncode == 0, info.stderr
    counts = {m[0]: (m[1], int(m[2])) for m in re.findall(
        r'Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \| Serialization Format: cdr',
        info.stdout)}
    assert set(counts) == set(BAG_TOPICS), info.stdout
    decoded = _decoded(bag)
    total = 0
    for topic, type_name in BAG_TOPICS.items():
        assert counts[topic][0] == type_name
        assert counts[topic][1] >= 5, info.stdout
        assert len(decoded[topic]) == counts[topic][1]
        total += counts[topic][1]
        expected = helpers.fill_message(helpers.import_message(type_name), 1)
        schema_name, first = decoded[topic][0]
        assert schema_name == type_name
        assert first.robot == expected.robot
        assert first.header.frame_id == expected.header.frame_id
    assert f'Messages:          {total}' in info.stdout.splitlines()
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == 'mcap' and meta['message_count'] == total
    assert meta['relative_file_paths'] == ['bag_0.mcap']


def run_tool_bag(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    return ros2(env, 'bag', *args)


def test_bag_play_republishes(rclpy_context: Any, ros_env: dict[str, str],
                              ros_process: Any, tmp_path: Path) -> None:
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.serialization import serialize_message
    from swarm_msgs.msg import Proximity

    from swarm_bringup.ros2cli.bag import BagWriter

    # A bag of 20 Proximity messages 50 ms apart, written without ROS in the loop.
    bag = tmp_path / 'play_bag'
    writer = BagWriter(bag)
    topic = writer.add_topic('/play_test/proximity', 'swarm_msgs/msg/Proximity')
    for k in range(20):
        msg = Proximity(robot='robot_0', step=k, values=[0.1 * k, 0.5])
        writer.write(topic, serialize_message(msg), 1_000_000_000 + k * 50_000_000)
    writer.close()

    node = Node('play_listener', context=rclpy_context)
    steps: list[int] = []
    node.create_subscription(Proximity, '/play_test/proximity',
                             lambda m: steps.append(m.step), 100)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    # --loop: whenever discovery completes, whole passes of the bag follow.
    player = ros_process([str(helpers.SCRIPTS_DIR / 'ros2'), 'bag', 'play', str(bag),
                          '--loop', '-r', '4'], name='player')
    try:
        assert helpers.spin_until(executor, lambda: steps.count(19) >= 2, timeout=90),             player.output()
    finally:
        executor.shutdown()
        node.destroy_node()
    assert player.stop() == 0, player.log_path.read_text()
    # A complete pass (0..19 in order) between two step-19 messages.
    first = steps.index(19)
    second = steps.index(19, first + 1)
    assert steps[first + 1:second + 1] == list(range(20)), steps

