"""hw_bridge node (console script, own process) against the fake robot on a pty.

The fake robot runs in the test process (so the test sees the exact bytes it gets and
controls its faults); the bridge runs as ``hw_bridge`` in its own process, stopped by
PID at teardown; the test talks to it over DDS with a private rclpy context. Isolation
(ROS_DOMAIN_ID, LOCALHOST discovery) comes from tests/conftest.py; the bridge runs with
FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (helpers.ros_subprocess_env).
"""
from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import helpers

rclpy = pytest.importorskip('rclpy')
from ament_index_python.packages import get_package_prefix  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from swarm_msgs.msg import Proximity  # noqa: E402
from swarm_pso_node.ros.qos import COMMAND_QOS, SENSOR_QOS, STATUS_QOS  # noqa: E402

from hw_bridge.fake_robot import FakeRobot  # noqa: E402
from swarm_pso_node import auth, keyring, links  # noqa: E402

EXE = str(Path(get_package_prefix('hw_bridge')) / 'lib' / 'hw_bridge' / 'hw_bridge')
NS = '/robot_7'
IR = [0, 1024, 2048, 4095, 0, 0, 0, 4095]
EXPECTED = [v / 4095 for v in IR]          # default calibration: linear over 0..4095


@dataclass
class Rig:
    fake: FakeRobot
    proc: helpers.RosProcess
    node: Node
    executor: SingleThreadedExecutor
    cmd_pub: object
    key: bytes
    rings: dict = field(default_factory=dict)      # the run's keys (for forgeries)
    readings: list = field(default_factory=list)
    statuses: list = field(default_factory=list)

    def spin_until(self, predicate, timeout: float = 5.0) -> bool:
        return helpers.spin_until(self.executor, predicate, timeout=timeout, step=0.02)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def status(self) -> dict:
        return json.loads(self.statuses[-1].data)

    def fresh_status(self) -> dict:
        """A status the bridge published after this call (it publishes every second): a
        counter read as a test's baseline must not predate what other tests sent it while
        this probe was not spinning."""
        n = len(self.statuses)
        assert self.spin_until(lambda: len(self.statuses) >= n + 2, 30), 'no hw_status'
        return self.status()

    def send(self, linear: float, angular: float = 0.0, key: bytes | None | str = 'own',
             reading: Proximity | None = None, session: bytes | None = None) -> None:
        """A command tagged like the robot's learner does: answering the newest reading
        (or ``reading``) in its session (or ``session``); ``key``: another key, or None
        for no tag."""
        reading = self.readings[-1] if reading is None else reading
        session = bytes(reading.session) if session is None else session
        msg = TwistStamped()
        msg.header.stamp = reading.header.stamp
        msg.twist.linear.x, msg.twist.angular.z = linear, angular
        key = self.key if key == 'own' else key
        msg.header.frame_id = 'robot_7/base_link'
        if key is not None:
            stamp = struct.pack('<iI', msg.header.stamp.sec, msg.header.stamp.nanosec)
            msg.header.frame_id += links.CMD_TAG_SEP + links.command_tag(key, session, stamp,
                                                                         linear, angular)
        self.cmd_pub.publish(msg)


def _bridge_argv(port: str, *extra: str) -> list[str]:
    return [EXE, '--ros-args', '-r', f'__ns:={NS}', '-p', f'port:={port}',
            '-p', 'watchdog_s:=0.4', '-p', 'answer_timeout_s:=0.05',
            '-p', 'reconnect_max_s:=0.2', *extra]


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('hw_bridge')
    fake = FakeRobot('epuck', ir_values=IR, link_path=str(tmp / 'epuck0'))
    fake.start()
    rings = keyring.generate(8)
    keys_file = keyring.write_all(tmp, rings)['bridge_robot_7']   # its own file only
    keys = {r: ring.links[r] for r, ring in rings.items() if r.startswith('robot_')}
    proc = helpers.RosProcess(_bridge_argv(fake.port, '-p', f'keys_file:={keys_file}'),
                              helpers.ros_subprocess_env(os.environ), tmp / 'bridge.log')
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    node = Node('hw_bridge_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    r = Rig(fake, proc, node, executor,
            node.create_publisher(TwistStamped, f'{NS}/cmd_vel', COMMAND_QOS), keys['robot_7'],
            rings)
    node.create_subscription(Proximity, f'{NS}/proximity', r.readings.append, SENSOR_QOS)
    node.create_subscription(String, f'{NS}/hw_status', r.statuses.append, STATUS_QOS)
    try:
        assert r.spin_until(lambda: len(r.readings) >= 3, timeout=15.0), proc.output()
        yield r
    finally:
        proc.stop()
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        fake.stop()


def test_publishes_activations_of_the_ir_values(rig: Rig) -> None:
    rig.fake.set_ir(IR)
    rig.spin_for(0.3)
    n = len(rig.readings)
    assert rig.spin_until(lambda: len(rig.readings) >= n + 3)
    msg = rig.readings[-1]
    assert msg.robot == 'robot_7' and list(msg.true_values) == []
    assert list(msg.values) == pytest.approx(EXPECTED)
    steps = [m.step for m in rig.readings[-3:]]
    assert steps == sorted(steps) and len(set(steps)) == 3
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    assert abs(stamp - time.time()) < 2.0                     # wall time, no /clock
    rig.fake.set_ir([4095, 0, 0, 0, 0, 0, 0, 2048])
    assert rig.spin_until(lambda: rig.readings[-1].values[0] == 1.0)
    assert rig.readings[-1].values[7] == pytest.approx(0.5, abs=1e-3)
    rig.fake.set_ir(IR)


def test_cmd_vel_drives_motors_then_watchdog_stops_them(rig: Rig) -> None:
    rig.fake.reset_records()
    # 0.064 m/s straight = half of the e-puck's 0.128 m/s = 500 steps/s on each wheel.
    end = time.monotonic() + 0.6
    while time.monotonic() < end:
        rig.send(0.064)
        rig.spin_for(0.05)
    assert rig.fake.wheel_speeds == (500, 500)
    assert b'D,500,500' in rig.fake.commands
    # spin in place: left -0.5, right +0.5 of max speed
    w = 2 * 0.5 * 0.128 / 0.053
    end = time.monotonic() + 0.4
    while time.monotonic() < end:
        rig.send(0.0, w)
        rig.spin_for(0.05)
    assert rig.fake.wheel_speeds == (-500, 500)
    last_cmd = time.monotonic()
    assert rig.spin_until(lambda: rig.fake.wheel_speeds == (0, 0), timeout=3.0)
    stopped_after = rig.fake.speed_history[-1][0] - last_cmd
    assert 0.25 < stopped_after < 1.2                        # watchdog_s = 0.4
    assert rig.spin_until(lambda: rig.status()['counters']['watchdog_stops'] >= 1)
    assert rig.fake.violations == []


def test_only_the_robots_own_commands_drive_the_motors(rig: Rig) -> None:
    """Unsigned, wrongly keyed and out-of-range commands never move a wheel; counted."""
    before = dict(rig.fresh_status()['counters'])
    rig.fake.reset_records()
    other = keyring.generate(1)['robot_0'].link('robot_0')
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        rig.send(0.064, key=None)
        rig.send(0.064, key=other)
        rig.send(1e308, 0.0)                                 # tagged, but out of range
        rig.spin_for(0.05)
    assert rig.fake.wheel_speeds == (0, 0)
    assert all((left, right) == (0, 0) for _, left, right in rig.fake.speed_history)

    def counted() -> bool:
        c = rig.status()['counters']
        return (c['unauthenticated_cmds'] - before.get('unauthenticated_cmds', 0) >= 20
                and c['rejected_cmds'] - before.get('rejected_cmds', 0) >= 10)
    assert rig.spin_until(counted, timeout=5.0), rig.status()
    # The robot's own command still drives it.
    end = time.monotonic() + 0.6
    while time.monotonic() < end:
        rig.send(0.064)
        rig.spin_for(0.05)
    assert rig.fake.wheel_speeds == (500, 500)
    assert rig.spin_until(lambda: rig.fake.wheel_speeds == (0, 0), timeout=3.0)


def test_replayed_and_other_session_commands_are_refused_and_counted(rig: Rig) -> None:
    """Issue 21: the hardware bridge took any tagged command, whatever its stamp. Now a
    command must answer one of its two newest readings in its session: a captured
    command for an older reading, or one of another session (a bridge restart), is
    refused and counted, and the motors stay stopped."""
    rig.spin_for(0.5)                                        # the watchdog stops them
    old = rig.readings[-1]
    assert len(bytes(old.session)) == 16 and any(bytes(old.auth))
    assert rig.spin_until(lambda: rig.readings[-1].step >= old.step + 3)
    before = dict(rig.fresh_status()['counters'])
    end = time.monotonic() + 0.6
    while time.monotonic() < end:
        rig.send(0.064, reading=old)                         # stale: a replay
        rig.send(0.064, session=keyring.new_session())       # another session
        rig.spin_for(0.05)
    assert rig.fake.wheel_speeds == (0, 0)

    def counted() -> bool:
        c = rig.status()['counters']
        return (c['replayed_cmds'] - before.get('replayed_cmds', 0) >= 5
                and c['unauthenticated_cmds'] - before.get('unauthenticated_cmds', 0) >= 5)
    assert rig.spin_until(counted, timeout=5.0), rig.status()
    # The reading's MAC verifies under the robot's link key.
    r = rig.readings[-1]
    stamp = struct.pack('<iI', r.header.stamp.sec, r.header.stamp.nanosec)
    assert bytes(r.auth) == links.reading_auth(rig.key, bytes(r.session), 'robot_7', stamp,
                                               r.step, r.values, r.true_values)


def test_garbled_and_dropped_answers_counted_never_published(rig: Rig) -> None:
    rig.fake.set_ir(IR)
    assert rig.spin_until(lambda: rig.status()['link_up'])
    before = rig.fresh_status()['counters']
    rig.readings.clear()
    modes = ['digits', 'short', 'long', 'junk', 'empty_field']
    for mode in modes:
        rig.fake.garble_next(1, mode)
    rig.fake.drop_next(2)
    assert rig.spin_until(lambda: rig.status()['counters']['malformed']
                          >= before['malformed'] + len(modes)
                          and rig.status()['counters']['timeouts'] >= before['timeouts'] + 2,
                          timeout=8.0), rig.statuses[-1].data
    rig.spin_for(0.3)
    assert rig.readings, 'publishing resumed after the faults'
    for msg in rig.readings:                                 # only real readings went out
        assert list(msg.values) == pytest.approx(EXPECTED)
        assert all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in msg.values)
    # every protocol error stopped the motors
    assert rig.fake.commands.count(b'D,0,0') >= 1


def test_reconnects_after_a_dropped_link(rig: Rig) -> None:
    drops = rig.fresh_status()['counters']['link_drops']
    rig.fake.disconnect()
    assert rig.spin_until(lambda: not rig.status()['link_up'], timeout=3.0)
    rig.spin_for(0.2)
    n = len(rig.readings)
    rig.spin_for(0.6)
    assert len(rig.readings) == n                            # nothing while down
    rig.fake.reset_records()
    rig.fake.reconnect()
    assert rig.spin_until(lambda: len(rig.readings) >= n + 3, timeout=8.0), rig.proc.output()
    status = rig.status()
    assert status['counters']['link_drops'] == drops + 1
    assert status['counters']['reconnects'] >= 1
    assert rig.fake.commands[0] == b'D,0,0'                  # safe start after reconnect
    assert rig.proc.output().count('link lost') == 1          # logged once
    assert rig.proc.poll() is None


def test_sigterm_stops_the_motors_and_exits_0(tmp_path, ros_env) -> None:
    with FakeRobot('epuck', ir_values=IR, link_path=str(tmp_path / 'e1')) as fake:
        proc = helpers.RosProcess(_bridge_argv(fake.port, '-p', 'watchdog_s:=5.0',
                                               '-p', 'auth:=false'),
                                  helpers.ros_subprocess_env(ros_env), tmp_path / 'b.log')
        context = Context()
        rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']),
                   signal_handler_options=SignalHandlerOptions.NO)
        node = Node('hw_sigterm_probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        pub = node.create_publisher(TwistStamped, f'{NS}/cmd_vel', COMMAND_QOS)
        try:
            msg = TwistStamped()
            msg.twist.linear.x = 0.128
            deadline = time.monotonic() + 15.0
            while fake.wheel_speeds != (1000, 1000) and time.monotonic() < deadline:
                pub.publish(msg)
                executor.spin_once(timeout_sec=0.05)
            assert fake.wheel_speeds == (1000, 1000), proc.output()
            proc.send_signal(signal.SIGTERM)
            assert proc.proc.wait(timeout=10) == 0, proc.output()
            assert fake.commands[-1] == b'D,0,0' and fake.wheel_speeds == (0, 0)
        finally:
            proc.stop()
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()


def test_its_learners_signed_done_ends_the_bridge(tmp_path, ros_env) -> None:
    """A status signed by robot_7's learner (its own key file) saying done: the bridge,
    checking it with robot_7's public key from its own file, stops and exits 0."""
    from rclpy.serialization import serialize_message
    from swarm_msgs.msg import LearnerStatus
    from swarm_pso_node.ros.cdr import sign_status
    rings = keyring.generate(8)
    paths = keyring.write_all(tmp_path, rings)
    with FakeRobot('epuck', ir_values=IR, link_path=str(tmp_path / 'e3')) as fake:
        proc = helpers.RosProcess(_bridge_argv(fake.port, '-p',
                                               f"keys_file:={paths['bridge_robot_7']}"),
                                  helpers.ros_subprocess_env(ros_env), tmp_path / 'b.log')
        context = Context()
        rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']),
                   signal_handler_options=SignalHandlerOptions.NO)
        node = Node('hw_done_probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        pub = node.create_publisher(LearnerStatus, f'{NS}/status', STATUS_QOS)
        try:
            assert helpers.spin_until(executor, lambda: pub.get_subscription_count() > 0,
                                      timeout=30.0), proc.output()
            done = bytes(serialize_message(LearnerStatus(robot='robot_7', phase='done')))
            signer = auth.Signer(keyring.load(paths['robot_7']).signing_key(), auth.STATUS)
            pub.publish(sign_status(done, signer))
            deadline = time.monotonic() + 30.0
            while proc.poll() is None and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.1)
            assert proc.proc.wait(timeout=10) == 0, proc.output()
            assert 'robot_7: learner done; stopping' in proc.output()
        finally:
            proc.stop()
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()


def test_services_and_sigint_answered_while_the_serial_link_hangs(tmp_path, ros_env) -> None:
    """Serial I/O is off the executor thread: while every transaction waits out its 5 s
    deadline (the robot answers nothing), a parameter service call is answered before the
    bridge has even given up on the hung command, and SIGINT ends the process with 0
    (saying that the motor stop could not be confirmed) instead of waiting for the port."""
    from rcl_interfaces.srv import ListParameters
    with FakeRobot('epuck', ir_values=IR, link_path=str(tmp_path / 'e2')) as fake:
        proc = helpers.RosProcess(_bridge_argv(fake.port, '-p', 'auth:=false',
                                               '-p', 'answer_timeout_s:=5.0'),
                                  helpers.ros_subprocess_env(ros_env), tmp_path / 'b.log')
        context = Context()
        rclpy.init(context=context, domain_id=int(ros_env['ROS_DOMAIN_ID']),
                   signal_handler_options=SignalHandlerOptions.NO)
        node = Node('hw_hang_probe', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        readings: list = []
        node.create_subscription(Proximity, f'{NS}/proximity', readings.append, SENSOR_QOS)
        client = node.create_client(ListParameters, f'{NS}/hw_bridge/list_parameters')
        try:
            assert helpers.spin_until(executor, lambda: len(readings) >= 2, timeout=30.0), \
                proc.output()
            assert client.wait_for_service(timeout_sec=30.0)
            dropped = fake.answers_dropped
            fake.drop_prob = 1.0              # from now on the robot answers nothing
            assert helpers.spin_until(executor, lambda: fake.answers_dropped > dropped,
                                      timeout=30.0)
            commands = len(fake.commands)     # the bridge now waits on this one for 5 s
            future = client.call_async(ListParameters.Request())
            assert helpers.spin_until(executor, future.done, timeout=30.0), proc.output()
            assert 'port' in future.result().result.names
            # Answered while the hung command was still pending (a timer blocked in the
            # transaction would have served it only after the next command, a stop).
            assert len(fake.commands) == commands, fake.commands[commands:]
            proc.send_signal(signal.SIGINT)
            assert proc.proc.wait(timeout=60) == 0, proc.output()
            out = proc.output()
            assert 'serial link busy at shutdown' in out and 'Traceback' not in out, out
        finally:
            proc.stop()
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()


def test_a_forged_done_does_not_end_the_bridge(rig: Rig) -> None:
    """Only a status signed by robot_7's learner can end its bridge: an unsigned `done`,
    one signed by another robot (an insider with robot_6's file) and one of robot_7's key
    with a seq near 2**63 are dropped and counted (status_rejected); it keeps running."""
    from rclpy.serialization import serialize_message
    from swarm_msgs.msg import LearnerStatus
    from swarm_pso_node.ros.cdr import sign_status
    pub = rig.node.create_publisher(LearnerStatus, f'{NS}/status', STATUS_QOS)
    assert rig.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    done = bytes(serialize_message(LearnerStatus(robot='robot_7', phase='done')))
    far = auth.Signer(rig.rings['robot_7'].signing_key(), auth.STATUS)
    far.last_seq = 2**63 - 100
    forged = (done, sign_status(done, auth.Signer(rig.rings['robot_6'].signing_key(), auth.STATUS)),
              sign_status(done, far))
    for data in forged:                     # one at a time: the status QoS keeps the last
        before = rig.fresh_status()['counters']['status_rejected']
        pub.publish(data)
        assert rig.spin_until(
            lambda: rig.status()['counters']['status_rejected'] == before + 1, 60), rig.status()
    assert rig.proc.proc.poll() is None, rig.proc.output()
    n = len(rig.readings)
    assert rig.spin_until(lambda: len(rig.readings) >= n + 3)
    pub.destroy()


@pytest.mark.parametrize('params, message', [
    (['-p', 'backend:=roomba'], 'backend'),
    (['-p', 'control_period:=-1.0'], 'control_period'),
    (['-p', 'port:='], 'port'),
    (['-p', 'calibration:=/nonexistent/ir.yaml'], 'calibration'),
    (['-p', 'backend:=khepera3', '-p', 'profile:=epuck', '-p', 'firmware:=3.0'], 'sensors'),
    (['-p', 'firmware:=three', '-p', 'backend:=khepera3'], 'firmware'),
    ([], 'keys_file'),
])
def test_bad_parameters_exit_2_with_one_line(params, message, ros_env, tmp_path) -> None:
    argv = [EXE, '--ros-args', '-r', f'__ns:={NS}', '-p', f'port:={tmp_path / "tty"}', *params]
    done = subprocess.run(argv, env=helpers.ros_subprocess_env(ros_env), capture_output=True,
                          text=True, timeout=30)
    assert done.returncode == 2, done.stdout + done.stderr
    errors = [line for line in done.stderr.splitlines() if 'hw_bridge: error' in line]
    assert len(errors) == 1 and message in errors[0].lower(), done.stderr
    assert 'Traceback' not in done.stderr
