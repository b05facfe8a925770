"""The simulation bridge node: topics, lockstep, dead robots, services, parameters, signals.

The bridge runs as a subprocess (its console script) with responder subprocesses
(``sim_bridge.responder``) as robots; an in-process observer node checks what is on the
wire. Every test gets a DDS domain of its own and kills what it started (by PID, through
the ``ros_process`` fixture). Timeouts are generous upper bounds; no timing is asserted.
"""
from __future__ import annotations

import json
import signal
import struct
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pytest

import helpers

PERIOD_NS = 128_000_000
BRIDGE = helpers.REPO_ROOT / 'ros2_ws' / 'install' / 'sim_bridge' / 'lib' / 'sim_bridge' / 'bridge'


# ------------------------------------------------------------------------- fixtures
@pytest.fixture
def domain() -> Iterator[int]:
    """A ROS_DOMAIN_ID for this test alone (reserved by lock file, see helpers)."""
    domain_id, lock = helpers.allocate_domain_id()
    try:
        yield domain_id
    finally:
        lock.close()


@pytest.fixture
def context(domain: int) -> Iterator[Any]:
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield ctx
    finally:
        ctx.try_shutdown()


@pytest.fixture
def start(ros_process: Callable[..., helpers.RosProcess], domain: int):
    """start(kind, *ros_args, name=...) -> RosProcess for 'bridge' or 'responder k'."""
    env = {'ROS_DOMAIN_ID': str(domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}

    def bridge(*params: str, name: str = 'bridge',
               params_file: Path | None = None) -> helpers.RosProcess:
        argv = [str(BRIDGE), '--ros-args']
        if params_file is not None:
            argv += ['--params-file', str(params_file)]
        if not any(p.startswith('auth:=') for p in params):
            params = ('auth:=false', *params)    # authentication has tests of its own
        for p in params:
            argv += ['-p', p]
        return ros_process(argv, env=env, name=name)

    def responder(k: int, *params: str) -> helpers.RosProcess:
        argv = helpers.python_argv('-m', 'sim_bridge.responder', '--ros-args',
                                   '-r', f'__ns:=/robot_{k}')
        for p in params:
            argv += ['-p', p]
        return ros_process(argv, env=env, name=f'responder_{k}')

    return bridge, responder


class Observer:
    """An in-process node recording what the bridge publishes."""

    def __init__(self, context: Any, robots: int = 4, key: bytes | None = None) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rosgraph_msgs.msg import Clock
        from swarm_msgs.msg import BridgeStatus, Proximity, TrackedPoses
        from swarm_pso_node.ros.control_client import ControlClients

        from swarm_pso_node.ros.qos import CLOCK_QOS, SENSOR_QOS, STATUS_QOS, TRACKING_QOS

        self.node = Node('bridge_observer', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.proximity: dict[int, list[Any]] = {k: [] for k in range(robots)}
        self.poses: list[Any] = []
        self.clock: list[Any] = []
        self.status: list[Any] = []
        for k in range(robots):
            self.node.create_subscription(Proximity, f'/robot_{k}/proximity',
                                          lambda m, k=k: self.proximity[k].append(m),
                                          SENSOR_QOS)
        self.node.create_subscription(TrackedPoses, '/tracking/poses', self.poses.append,
                                      TRACKING_QOS)
        self.node.create_subscription(Clock, '/clock', self.clock.append, CLOCK_QOS)
        self.node.create_subscription(BridgeStatus, '/bridge/status', self.status.append,
                                      STATUS_QOS)
        self.status_raw: list[bytes] = []           # as received (signed with auth on)
        self.node.create_subscription(BridgeStatus, '/bridge/status', self.status_raw.append,
                                      STATUS_QOS, raw=True)
        # Unsigned unless given the operator key (the bridges here run with auth off).
        self.control = ControlClients(self.node, key)
        self.reset, self.pause = self.control.reset, self.control.pause

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 30.0) -> bool:
        return helpers.spin_until(self.executor, predicate, timeout=timeout)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, client: Any, request: Any, timeout: float = 30.0) -> Any:
        assert client.wait_for_service(timeout_sec=timeout), f'{client.srv_name} not served'
        future = client.call_async(request)
        assert self.spin_until(future.done, timeout), f'{client.srv_name}: no response'
        return future.result()

    def latest_status(self) -> Any:
        return self.status[-1] if self.status else None

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture
def observer(context: Any) -> Iterator[Observer]:
    obs = Observer(context)
    yield obs
    obs.destroy()


def stamp_ns(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def summary_of(proc: helpers.RosProcess) -> dict[str, Any]:
    lines = [ln for ln in proc.output().splitlines() if '"bridge_summary"' in ln]
    assert lines, proc.output()
    return json.loads(lines[-1][lines[-1].index('{'):])


# --------------------------------------------------------------------- lockstep
@pytest.mark.parametrize('raw', [True, False], ids=['raw_bytes', 'message_objects'])
def test_topics_types_and_lockstep(start, observer: Observer, raw: bool) -> None:
    bridge, responder = start
    flag = f'raw_transport:={str(raw).lower()}'
    robots = [responder(k, flag) for k in range(4)]
    # The message-object path also publishes range and bearing.
    proc = bridge('robots:=4', 'bridge.startup_timeout:=60.0', 'bridge.step_timeout:=2.0', flag,
                  f'publish_rab:={str(not raw).lower()}')
    proc.wait_for_output(r'start: 4/4 robot\(s\) live', timeout=90)

    expected = {'/clock': 'rosgraph_msgs/msg/Clock',
                '/tracking/poses': 'swarm_msgs/msg/TrackedPoses',
                '/bridge/status': 'swarm_msgs/msg/BridgeStatus'}
    for k in range(4):
        expected[f'/robot_{k}/proximity'] = 'swarm_msgs/msg/Proximity'
        expected[f'/robot_{k}/cmd_vel'] = 'geometry_msgs/msg/TwistStamped'
        if not raw:
            expected[f'/robot_{k}/range_bearing'] = 'swarm_msgs/msg/RangeBearing'

    def graph_complete() -> bool:
        topics = dict(observer.node.get_topic_names_and_types())
        return all(expected[t] in topics.get(t, []) for t in expected)

    assert observer.spin_until(graph_complete, 30), observer.node.get_topic_names_and_types()
    # Node names arrive with the participant data, possibly after the endpoints.
    node = observer.node
    assert observer.spin_until(lambda: [p.node_name for p in node.get_publishers_info_by_topic(
        '/robot_0/proximity')] == ['sim_bridge'], 30)
    assert observer.spin_until(lambda: 'sim_bridge' in [
        s.node_name for s in node.get_subscriptions_info_by_topic('/robot_2/cmd_vel')], 30)
    services = dict(observer.node.get_service_names_and_types())
    assert services.get('/bridge/reset') == ['swarm_msgs/srv/Reset']
    assert services.get('/bridge/pause') == ['swarm_msgs/srv/Pause']

    assert observer.spin_until(lambda: all(len(v) >= 20 for v in observer.proximity.values())
                               and len(observer.poses) >= 5 and observer.status, 60)
    for k, msgs in observer.proximity.items():
        for m in msgs:
            # Stamps are exactly step x control period: learners echo them bit for bit.
            assert stamp_ns(m) == m.step * PERIOD_NS
            assert m.robot == f'robot_{k}' and m.header.frame_id == f'robot_{k}/base_link'
            assert len(m.values) == 9 and len(m.true_values) == 9
            assert all(0.0 <= v <= 1.0 for v in m.values)
        steps = [m.step for m in msgs]
        assert steps == sorted(steps) and steps[-1] > steps[0]
    for m in observer.poses:
        assert m.header.frame_id == 'arena' and stamp_ns(m) % PERIOD_NS == 0
        assert [p.name for p in m.poses] == [f'robot_{k}' for k in range(4)]
    status = observer.latest_status()
    assert status.mode == 'lockstep' and not status.paused
    assert sorted(status.live_robots) == [f'robot_{k}' for k in range(4)]
    assert list(status.stale_robots) == []
    # Every robot answered every step (no timeouts) while all responders were up.
    assert status.timeouts == 0
    assert all(r.poll() is None for r in robots)


def test_dead_robot_never_stalls_the_swarm(start, observer: Observer) -> None:
    bridge, responder = start
    robots = [responder(k) for k in range(4)]
    proc = bridge('robots:=4', 'bridge.startup_timeout:=60.0', 'bridge.step_timeout:=0.3',
                  'bridge.max_misses:=2')
    proc.wait_for_output(r'start: 4/4 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: len(observer.proximity[0]) >= 5, 30)

    robots[3].kill()                                  # SIGKILL (UDP only: no /dev/shm left)
    killed_at = observer.proximity[0][-1].step

    def stale() -> bool:
        s = observer.latest_status()
        return s is not None and list(s.stale_robots) == ['robot_3']

    assert observer.spin_until(stale, 30), observer.latest_status()
    assert observer.latest_status().timeouts >= 2
    before = observer.proximity[0][-1].step
    assert observer.spin_until(lambda: observer.proximity[0][-1].step >= before + 20, 30)
    assert observer.proximity[0][-1].step > killed_at
    proc.wait_for_output(r'robot_3.*stale', timeout=10)

    # A robot that comes back is waited for again.
    responder(3)
    assert observer.spin_until(lambda: list(observer.latest_status().stale_robots) == []
                               and len(observer.latest_status().live_robots) == 4, 60)


def test_learners_that_left_are_not_waited_for(start, observer: Observer,
                                              tmp_path: Path) -> None:
    bridge, responder = start
    robots = [responder(k) for k in range(2)]
    # robot_2 "failed at start" (the launcher lists it); it is never seen on the graph.
    exits = tmp_path / 'exit_codes.txt'
    exits.write_text('robot_2 2\n')
    # Timeouts so long that waiting for a missing robot would blow the test's deadlines.
    proc = bridge('robots:=3', 'bridge.startup_timeout:=900.0', 'bridge.step_timeout:=60.0',
                  'bridge.max_misses:=100', f'exits_file:={exits}')
    proc.wait_for_output(r'start: 2/3 robot\(s\) live', timeout=120)
    assert observer.spin_until(lambda: len(observer.proximity[0]) >= 5, 60)
    # A learner that ends cleanly leaves the graph: not waited for from then on.
    robots[1].send_signal(signal.SIGINT)
    robots[1].proc.wait(timeout=30)
    before = observer.proximity[0][-1].step
    assert observer.spin_until(lambda: observer.proximity[0][-1].step >= before + 20, 90)
    proc.wait_for_output(r"\['robot_1'\]: learner left", timeout=10)
    # (The observer has spun little so far: it may not have had a status yet.)
    assert observer.spin_until(lambda: getattr(observer.latest_status(), 'departed', 0) == 2,
                               30)
    assert observer.latest_status().timeouts == 0
    assert observer.latest_status().invalid_commands == 0


def test_commands_only_from_the_robots_own_learner(start, observer: Observer,
                                                  tmp_path: Path) -> None:
    """With keys, a cmd_vel counts only if its frame_id tag verifies under the robot's key;
    forged, unsigned and out-of-range commands are dropped and counted on /bridge/status."""
    from geometry_msgs.msg import TwistStamped

    from swarm_pso_node import keyring, links
    from swarm_pso_node.ros.qos import COMMAND_QOS
    rings = keyring.generate(2)
    paths = keyring.write_all(tmp_path, rings)
    keys = rings['bridge'].links
    bridge, responder = start
    responder(0, f"keys_file:={paths['robot_0']}")   # robot_0's learner's own file
    responder(1)                                      # unsigned: never accepted
    proc = bridge('robots:=2', 'bridge.startup_timeout:=5.0', 'bridge.step_timeout:=0.3',
                  'bridge.max_misses:=2', 'auth:=true', f"keys_file:={paths['bridge']}")
    proc.wait_for_output(r'start: 1/2 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: len(observer.proximity[0]) >= 5, 30)
    forger = observer.node.create_publisher(TwistStamped, '/robot_0/cmd_vel', COMMAND_QOS)
    assert observer.spin_until(lambda: observer.node.count_subscribers('/robot_0/cmd_vel') > 0)
    st = observer.proximity[0][-1].header.stamp
    stamp = struct.pack('<iI', st.sec, st.nanosec)
    for linear, key in ((1e308, None), (0.05, None), (0.05, keys['robot_1'])):
        cmd = TwistStamped()
        cmd.header.stamp = st
        cmd.twist.linear.x = linear
        session = bytes(observer.proximity[0][-1].session)     # the current one
        tag = links.command_tag(key, session, stamp, linear, 0.0) if key else '0' * 32
        cmd.header.frame_id = f'robot_0/base_link#{tag}'
        forger.publish(cmd)

    def counted() -> bool:
        s = observer.latest_status()
        return s is not None and s.invalid_commands >= 1 and s.unauthenticated_commands >= 5
    assert observer.spin_until(counted, 30), observer.latest_status()
    s = observer.latest_status()
    assert list(s.stale_robots) == ['robot_1'] and list(s.live_robots) == ['robot_0']
    # Auth on: control only for the operator (its key is in the bridge's file), not open.
    res = observer.call(observer.pause, observer.control.pause_request(True))
    assert not res.success and res.message.startswith('refused'), res.message
    before = observer.proximity[0][-1].step
    assert observer.spin_until(lambda: observer.proximity[0][-1].step >= before + 20, 30)
    proc.send_signal(signal.SIGINT)
    assert proc.proc.wait(timeout=30) == 0, proc.output()
    summary = summary_of(proc)
    assert summary['invalid_commands'] == 1 and summary['unauthenticated_commands'] >= 5


def test_late_robot_joins_after_startup_timeout(start, observer: Observer) -> None:
    bridge, responder = start
    responder(0)
    proc = bridge('robots:=2', 'bridge.startup_timeout:=3.0', 'bridge.step_timeout:=0.3')
    proc.wait_for_output(r'start: 1/2 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: observer.status and
                               list(observer.latest_status().stale_robots) == ['robot_1'], 30)
    responder(1)
    assert observer.spin_until(lambda: len(observer.latest_status().live_robots) == 2, 60)


# --------------------------------------------------------------------- services
def test_pause_and_reset(start, observer: Observer) -> None:
    bridge, responder = start
    for k in range(4):
        responder(k)
    proc = bridge('robots:=4', 'bridge.startup_timeout:=60.0', 'bridge.step_timeout:=2.0')
    proc.wait_for_output(r'start: 4/4 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: len(observer.proximity[0]) >= 5, 30)

    res = observer.call(observer.pause, observer.control.pause_request(True))
    assert res.success, res.message
    observer.spin_for(1.0)                       # let what was in flight arrive
    paused_step = observer.proximity[0][-1].step
    n_poses = len(observer.poses)
    observer.spin_for(1.5)
    assert observer.proximity[0][-1].step == paused_step
    assert observer.latest_status().paused

    res = observer.call(observer.reset, observer.control.reset_request())
    assert res.success, res.message
    # The reset readings are the next step (time never goes back), with new poses.
    assert observer.spin_until(lambda: observer.proximity[0][-1].step == paused_step + 1, 10)
    assert observer.spin_until(lambda: len(observer.poses) > n_poses, 10)
    old = np.array([[p.x, p.y] for p in observer.poses[n_poses - 1].poses])
    new = np.array([[p.x, p.y] for p in observer.poses[-1].poses])
    assert stamp_ns(observer.poses[-1]) == (paused_step + 1) * PERIOD_NS
    assert np.abs(new - old).max() > 1e-3
    observer.spin_for(1.0)
    assert observer.proximity[0][-1].step == paused_step + 1     # still paused

    res = observer.call(observer.pause, observer.control.pause_request(False))
    assert res.success
    assert observer.spin_until(lambda: observer.proximity[0][-1].step > paused_step + 10, 30)
    assert observer.spin_until(lambda: not observer.latest_status().paused, 10)


def test_the_bridge_signs_its_status(start, observer: Observer, tmp_path: Path) -> None:
    """With auth on, every /bridge/status is signed by the bridge's Ed25519 key: it
    verifies under the public key a learner's file holds, and its seq grows (learners
    take only verified statuses as a sign of life)."""
    from swarm_pso_node import auth, keyring
    from swarm_pso_node.ros import cdr

    paths = keyring.write_all(tmp_path, keyring.generate(1))
    bridge, responder = start
    responder(0, f"keys_file:={paths['robot_0']}")
    proc = bridge('robots:=1', 'bridge.startup_timeout:=60.0', 'auth:=true',
                  f"keys_file:={paths['bridge']}")
    proc.wait_for_output(r'start: 1/1 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: len(observer.status_raw) >= 3, 30)
    v = auth.bridge_status_verifier(keyring.load(paths['robot_0']), auth.max_ahead_ns(30.0))
    seqs = [cdr.parse_status_tail(d)[0] for d in observer.status_raw]
    assert all(cdr.bridge_status_ok(v, d) for d in observer.status_raw), v.counts()
    assert seqs == sorted(set(seqs))
    assert not cdr.bridge_status_ok(v, observer.status_raw[-1])      # a replay


def test_control_served_only_to_the_operator(start, context: Any, domain: int,
                                             ros_env: dict[str, str], tmp_path: Path) -> None:
    """With an operator key the services refuse outsiders (unsigned, another key, a
    replay, a pause's tag on a reset, std_srvs types) with a reason, count and log them;
    the operator's signed requests (here and from ``scripts/ros2 bridge``) work."""
    import subprocess

    from swarm_pso_node import keyring

    paths = keyring.write_all(tmp_path, keyring.generate(1))
    bridge, responder = start
    responder(0, f"keys_file:={paths['robot_0']}")
    proc = bridge('robots:=1', 'bridge.startup_timeout:=60.0', 'bridge.step_timeout:=2.0',
                  'auth:=true', f"keys_file:={paths['bridge']}")   # it holds the operator key
    proc.wait_for_output(r'start: 1/1 robot\(s\) live', timeout=90)
    operator = Observer(context, robots=1, key=keyring.load(paths['operator']).operator)
    outsider = Observer(context, robots=1)
    other = Observer(context, robots=1, key=bytes(32))          # a key of its own
    try:
        assert outsider.spin_until(lambda: len(outsider.proximity[0]) >= 3, 30)
        refused = 0
        for obs in (outsider, other):
            for client, request in ((obs.pause, obs.control.pause_request(True)),
                                    (obs.reset, obs.control.reset_request())):
                res = obs.call(client, request)
                refused += 1
                assert not res.success and 'refused' in res.message, res.message
        step = outsider.proximity[0][-1].step
        assert outsider.spin_until(lambda: outsider.proximity[0][-1].step > step + 5, 30)

        signed = operator.control.pause_request(True)
        assert operator.call(operator.pause, signed).success
        assert operator.spin_until(lambda: operator.status and operator.latest_status().paused)
        res = outsider.call(outsider.pause, signed)            # the same request again
        assert not res.success and 'replay' in res.message, res.message
        forged = operator.control.reset_request()
        forged.auth = operator.control.pause_request(False).auth   # a tag of another call
        assert not operator.call(operator.reset, forged).success
        refused += 2
        env = dict(ros_env, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        # The attack: the old interface finds no server (nothing frozen, nothing
        # to count).
        old = subprocess.run([str(helpers.SCRIPTS_DIR / 'ros2'), 'service', 'call',
                              '/bridge/pause', 'std_srvs/srv/SetBool', '{data: true}',
                              '--timeout', '5'], env=env, capture_output=True, text=True,
                             timeout=120)
        assert old.returncode == 1 and 'not available' in old.stderr, old.stdout + old.stderr
        cli = [str(helpers.SCRIPTS_DIR / 'ros2'), 'bridge']
        res = subprocess.run(cli + ['resume', '--timeout', '60'], env=env,
                             capture_output=True, text=True, timeout=120)
        refused += 1
        assert res.returncode == 1 and 'refused' in res.stderr, res.stdout + res.stderr
        res = subprocess.run(cli + ['resume', '--keys', str(paths['operator']), '--timeout',
                                    '60'], env=env, capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and 'running at step' in res.stdout, res.stdout + res.stderr
        bad = subprocess.run(cli + ['pause', '--keys', str(paths['robot_0'])], env=env,
                             capture_output=True, text=True, timeout=60)
        assert bad.returncode == 1 and 'no operator key' in bad.stderr, bad.stderr
        assert operator.spin_until(lambda: not operator.latest_status().paused
                                   and operator.latest_status().control_refused == refused, 30)
    finally:
        for obs in (operator, outsider, other):
            obs.destroy()
    assert 'call refused' in proc.output()
    proc.send_signal(signal.SIGINT)
    assert proc.proc.wait(timeout=30) == 0
    assert summary_of(proc)['control_refused'] == refused


# ------------------------------------------------------------ free run, limits, signals
def test_free_run_and_max_steps(start, observer: Observer) -> None:
    bridge, responder = start
    responder(0)
    # The run lasts ~1 s of wall time: start paused and let it go only once the observer
    # has discovered the bridge (on a loaded machine discovery alone can take longer).
    proc = bridge('robots:=1', 'bridge.mode:=free_run', 'bridge.real_time_factor:=20.0',
                  'max_steps:=150', 'bridge.startup_timeout:=60.0', 'bridge.start_paused:=true')
    assert observer.spin_until(lambda: observer.status and observer.node.count_publishers(
        '/robot_0/proximity') >= 1, 90)
    assert observer.call(observer.pause, observer.control.pause_request(False)).success
    assert observer.spin_until(lambda: len(observer.proximity[0]) >= 10, 90)
    assert all(stamp_ns(m) == m.step * PERIOD_NS for m in observer.proximity[0])
    assert proc.proc.wait(timeout=90) == 0
    summary = summary_of(proc)
    assert summary['mode'] == 'free_run' and summary['step'] == 150


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_exits_zero(start, sig: int) -> None:
    bridge, _ = start
    proc = bridge('robots:=2', 'bridge.startup_timeout:=0.5', 'bridge.step_timeout:=0.05')
    proc.wait_for_output(r'start: 0/2', timeout=90)
    time.sleep(0.5)
    proc.send_signal(sig)
    assert proc.proc.wait(timeout=30) == 0, proc.output()
    assert 'Traceback' not in proc.output()
    assert summary_of(proc)['step'] > 0


@pytest.mark.parametrize('params, needle', [
    (('arena.side:=100.0',), 'arena.side'),
    (('bridge.mode:=foo',), 'bridge.mode'),
    (('arena.heterogeneity:=weird',), 'arena.heterogeneity'),
    (('robots:=0',), 'robots'),
    (('arena.side:=2',), 'arena.side'),           # an integer for a double parameter
    (('arena.sid:=2.0',), 'arena.sid'),           # a typo is not silently ignored
    (('arena.control_period:=0.128', 'arena.substeps:=1'), 'substep'),   # cross-field
    (('arena.profile:=/nonexistent/profile.yaml',), 'profile'),
    (('robot_names:=[a,a]',), 'robot_names'),
])
def test_invalid_parameters_exit_2(start, params: tuple[str, ...], needle: str) -> None:
    bridge, _ = start
    proc = bridge(*params)
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    out = proc.output()
    assert 'Traceback' not in out and needle in out, out
    assert any('invalid' in ln and needle in ln for ln in out.splitlines()), out


@pytest.mark.parametrize('text', [
    'sim_bridge:\n  ros__parameters:\n    arena:\n      side: [1.0, oops\n',     # not YAML
    'sim_bridge:\n  ros__parameters:\n    arena:\n      side: 55.0\n',           # out of range
])
def test_invalid_params_file_exits_2(start, tmp_path: Path, text: str) -> None:
    bridge, _ = start
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text)
    proc = bridge(params_file=bad)
    assert proc.proc.wait(timeout=60) == 2, proc.output()
    out = proc.output()
    assert 'Traceback' not in out and 'invalid' in out, out


def test_experiment_keys_take_their_name_meaning_and_range_from_the_schema() -> None:
    """One owner: the bridge's parameters that are experiment keys are declared under the
    key's own name with the schema's default, range and description; an unset (null) key
    is declared by type, without a value."""
    from rclpy.parameter import Parameter

    from sim_bridge import bridge_node, bridge_params
    from swarm_pso_node.learning import experiment
    decls = bridge_node.declarations()
    for key in bridge_params.EXPERIMENT_KEYS:
        section, _, name = key.rpartition('.')
        p = experiment.PARAMETERS[section][name]
        default, fields = decls[key]
        assert fields['description'].startswith(p.description), key
        if p.default is None:
            assert default is Parameter.Type.DOUBLE, key
        else:
            assert default == p.default and type(default) is type(p.default), key
        if p.low is not None and not isinstance(p.default, bool):
            rng = (fields.get('integer_range') or fields.get('floating_point_range'))[0]
            assert (rng.from_value, rng.to_value) == (p.low, p.high), key
    assert not set(bridge_params.OWN) & set(bridge_params.EXPERIMENT_KEYS)


def test_the_launchers_params_file_configures_the_bridge(start, tmp_path: Path) -> None:
    """prepare()'s bridge.yaml (dotted experiment keys, unset ones left out) is what the
    bridge declares: it starts with the experiment's values and its own seed."""
    from swarm_bringup import run
    out = tmp_path / 'run'
    assert run.main(['prepare', '--out', str(out), '--config',
                     str(helpers.REPO_ROOT / 'configs' / 'smoke.yaml'), '--engine', 'ros',
                     '--set', 'arena.side=1.5', '--set', 'seed=7',
                     '--set', 'arena.sensor_noise=0.02']) == 0
    bridge, _ = start
    proc = bridge('max_steps:=3', 'bridge.startup_timeout:=0.2', 'bridge.step_timeout:=0.05',
                  params_file=out / 'params' / 'bridge.yaml')
    assert proc.proc.wait(timeout=90) == 0, proc.output()
    assert 'arena 1.5 m' in proc.output() and 'seed 7' in proc.output(), proc.output()
    assert summary_of(proc)['step'] == 3


def test_old_commands_neither_revive_nor_count_and_an_outsider_hides_no_departure(
        start, observer: Observer, tmp_path: Path) -> None:
    """Issue 21: a dead robot came back to life on any valid old command (the bridge
    then waited for it at every step), commands of an earlier session verified again,
    and an outside publisher on /robot_k/cmd_vel hid a learner's departure. Now: an
    authentic command of this session for an old step is counted (replayed_commands) and
    revives nobody; one of another session is unauthenticated; and a learner that leaves
    is seen to leave although an outsider keeps publishing on its topic."""
    from geometry_msgs.msg import TwistStamped

    from swarm_pso_node import keyring, links
    from swarm_pso_node.ros.qos import COMMAND_QOS
    rings = keyring.generate(3)
    paths = keyring.write_all(tmp_path, rings)
    keys = rings['bridge'].links
    keys_file = paths['bridge']
    bridge, responder = start
    responder(0, f"keys_file:={paths['robot_0']}")
    leaver = responder(2, f"keys_file:={paths['robot_2']}")
    # Long timeouts: a robot revived by an old command would stall each step for 60 s.
    proc = bridge('robots:=3', 'bridge.startup_timeout:=8.0', 'bridge.step_timeout:=60.0',
                  'bridge.max_misses:=100', 'auth:=true', f'keys_file:={keys_file}')
    proc.wait_for_output(r'start: 2/3 robot\(s\) live', timeout=120)
    assert observer.spin_until(lambda: len(observer.proximity[1]) >= 3, 60)
    forger = observer.node.create_publisher(TwistStamped, '/robot_1/cmd_vel', COMMAND_QOS)
    outsider = observer.node.create_publisher(TwistStamped, '/robot_2/cmd_vel', COMMAND_QOS)
    assert observer.spin_until(lambda: observer.node.count_subscribers('/robot_1/cmd_vel') > 0
                               and observer.node.count_publishers('/robot_2/cmd_vel') >= 2)
    old = observer.proximity[1][0]            # robot_1's (silent learner's) first reading
    session = bytes(old.session)
    stamp = struct.pack('<iI', old.header.stamp.sec, old.header.stamp.nanosec)

    def command(sess: bytes) -> TwistStamped:
        cmd = TwistStamped()
        cmd.header.stamp = old.header.stamp
        cmd.twist.linear.x = 0.05
        cmd.header.frame_id = ('robot_1/base_link#'
                               + links.command_tag(keys['robot_1'], sess, stamp, 0.05, 0.0))
        return cmd
    assert observer.spin_until(lambda: observer.proximity[0][-1].step > old.step + 2)
    for _ in range(5):
        forger.publish(command(session))                    # authentic, an old step
        forger.publish(command(keyring.new_session()))      # another session
        observer.spin_for(0.1)

    def counted() -> bool:
        s = observer.latest_status()
        return s is not None and s.replayed_commands >= 5 and s.unauthenticated_commands >= 5
    assert observer.spin_until(counted, 30), observer.latest_status()
    s = observer.latest_status()
    assert list(s.stale_robots) == ['robot_1'] and s.timeouts == 0
    before = observer.proximity[0][-1].step
    assert observer.spin_until(lambda: observer.proximity[0][-1].step >= before + 20, 30)

    # robot_2's learner leaves while an outsider's publisher stays on its topic.
    outsider.publish(TwistStamped())
    leaver.send_signal(signal.SIGINT)
    leaver.proc.wait(timeout=30)
    proc.wait_for_output(r"\['robot_2'\]: learner left", timeout=30)
    assert observer.node.count_publishers('/robot_2/cmd_vel') >= 1
    before = observer.proximity[0][-1].step
    assert observer.spin_until(lambda: observer.proximity[0][-1].step >= before + 20, 30)
    proc.send_signal(signal.SIGINT)
    assert proc.proc.wait(timeout=30) == 0, proc.output()
    summary = summary_of(proc)
    assert summary['replayed_commands'] >= 5 and summary['timeouts'] == 0
    assert summary['departed'] >= 1


def test_commands_captured_before_a_restart_do_not_verify_after_it(
        start, observer: Observer, tmp_path: Path) -> None:
    """Issue 21: after --resume the bridge started again at stamp 0 with the same keys, so
    commands captured in the first session verified again (a replay won ~80 of 307
    steps). The restarted bridge (same keys file, same seed, as on --resume) draws a new
    session: every captured command is unauthenticated, none revives the robot."""
    from geometry_msgs.msg import TwistStamped

    from swarm_pso_node import keyring
    from swarm_pso_node.ros.qos import COMMAND_QOS
    paths = keyring.write_all(tmp_path, keyring.generate(1))
    keys_file = paths['bridge']
    captured: list[bytes] = []
    observer.node.create_subscription(TwistStamped, '/robot_0/cmd_vel', captured.append,
                                      COMMAND_QOS, raw=True)
    bridge, responder = start
    robot = responder(0, f"keys_file:={paths['robot_0']}")
    params = ('robots:=1', 'bridge.step_timeout:=0.3', 'bridge.max_misses:=2', 'auth:=true',
              f'keys_file:={keys_file}', 'seed:=5')
    first = bridge(*params, 'bridge.startup_timeout:=90.0', name='bridge_first')
    first.wait_for_output(r'start: 1/1 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: len(captured) >= 30 and observer.proximity[0], 60)
    session = bytes(observer.proximity[0][-1].session)
    first.send_signal(signal.SIGINT)
    assert first.proc.wait(timeout=30) == 0, first.output()
    robot.send_signal(signal.SIGINT)
    robot.proc.wait(timeout=30)
    replay = list(captured)

    observer.proximity[0].clear()
    second = bridge(*params, 'bridge.startup_timeout:=3.0', name='bridge_second')
    second.wait_for_output(r'start: 0/1 robot\(s\) live', timeout=90)
    assert observer.spin_until(lambda: observer.proximity[0], 30)
    assert bytes(observer.proximity[0][-1].session) != session
    forger = observer.node.create_publisher(TwistStamped, '/robot_0/cmd_vel', COMMAND_QOS)
    assert observer.spin_until(lambda: observer.node.count_subscribers('/robot_0/cmd_vel') > 0)
    for data in replay:                   # the first session's commands, stamps from 0
        forger.publish(data)
        observer.spin_for(0.02)

    def counted() -> bool:
        s = observer.latest_status()
        return s is not None and s.unauthenticated_commands >= len(replay)
    assert observer.spin_until(counted, 30), (observer.latest_status(), len(replay))
    s = observer.latest_status()
    assert s.replayed_commands == 0 and list(s.stale_robots) == ['robot_0']
