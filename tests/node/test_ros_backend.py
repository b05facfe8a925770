"""ros_robot (the adapter of robots with their own ROS 2 driver) against a fake epuck_ros2.

The fake driver (tests/fake_ros_driver.py) runs in the test process, so the test places
the robot, stops its readings and sees every Twist it gets; the adapter runs as
``ros_robot`` in its own process, stopped by PID. Isolation (ROS_DOMAIN_ID, LOCALHOST)
comes from tests/conftest.py.
"""
from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

import helpers

rclpy = pytest.importorskip('rclpy')
from ament_index_python.packages import get_package_prefix  # noqa: E402
from geometry_msgs.msg import PoseStamped, TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from swarm_msgs.msg import Proximity  # noqa: E402

from hw_bridge import ros_driver as rd  # noqa: E402
from swarm_pso_node import auth, keyring, links  # noqa: E402
from swarm_pso_node.learning.robot_profile import load_profile  # noqa: E402
from swarm_pso_node.ros.qos import COMMAND_QOS, SENSOR_QOS, STATUS_QOS  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from fake_ros_driver import FakeEpuck, FakeTurtlebot3  # noqa: E402

EXE = str(Path(get_package_prefix('hw_bridge')) / 'lib' / 'hw_bridge' / 'ros_robot')
NS, SCAN_NS = '/robot_7', '/robot_8'
START = (0.05, 0.30, math.pi)            # facing the wall x = 0, 1.5 cm from it
EPUCK = load_profile('epuck')


@dataclass
class Rig:
    fake: FakeEpuck
    node: Node
    executor: SingleThreadedExecutor
    cmd_pub: object
    key: bytes
    readings: list = field(default_factory=list)
    scan_readings: list = field(default_factory=list)
    statuses: list = field(default_factory=list)
    poses: list = field(default_factory=list)

    def spin_until(self, predicate, timeout: float = 15.0) -> bool:
        return helpers.spin_until(self.executor, predicate, timeout=timeout, step=0.01)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def status(self) -> dict:
        return json.loads(self.statuses[-1].data)

    def send(self, linear: float, angular: float = 0.0, key: bytes | None | str = 'own') -> None:
        """Answer the newest reading like a learner: its stamp, tagged in its session."""
        reading = self.readings[-1]
        msg = TwistStamped()
        msg.header.stamp = reading.header.stamp
        msg.twist.linear.x, msg.twist.angular.z = linear, angular
        key = self.key if key == 'own' else key
        msg.header.frame_id = 'robot_7/base_link'
        if key is not None:
            stamp = struct.pack('<iI', msg.header.stamp.sec, msg.header.stamp.nanosec)
            msg.header.frame_id += links.CMD_TAG_SEP + links.command_tag(
                key, bytes(reading.session), stamp, linear, angular)
        self.cmd_pub.publish(msg)

    def drive(self, linear: float, seconds: float, key='own') -> None:
        """Commands at the control rate for ``seconds``, as a learner sends them."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.send(linear, key=key)
            self.spin_for(0.1)


def _argv(ns: str, *extra: str) -> list[str]:
    return [EXE, '--ros-args', '-r', f'__ns:={ns}', '-p', 'backend:=ros',
            '-p', 'driver:=epuck_ros2', '-p', 'namespace:=/epuck7', '-p', 'watchdog_s:=0.5',
            '-p', 'stale_s:=0.5', *extra]


@pytest.fixture(scope='module')
def rig(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('ros_robot')
    rings = keyring.generate(9)
    keys_file = keyring.write_all(tmp, rings)['bridge_robot_7']   # its own file only
    keys = {r: ring.links[r] for r, ring in rings.items() if r.startswith('robot_')}
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ['ROS_DOMAIN_ID']),
               signal_handler_options=SignalHandlerOptions.NO)
    fake = FakeEpuck('/epuck7', 'robot_7', *START, context=context)
    node = Node('ros_robot_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(fake)
    executor.add_node(node)
    env = helpers.ros_subprocess_env(os.environ)
    proc = helpers.RosProcess(_argv(NS, '-p', f'keys_file:={keys_file}', '-p', 'odom_pose:=true',
                                    '-p', f'odom_origin_x:={START[0]}',
                                    '-p', f'odom_origin_y:={START[1]}',
                                    '-p', f'odom_origin_theta:={START[2]}'),
                              env, tmp / 'ros_robot.log')
    scan = helpers.RosProcess(_argv(SCAN_NS, '-p', 'sensors:=scan', '-p', 'auth:=false'),
                              env, tmp / 'ros_robot_scan.log')
    r = Rig(fake, node, executor,
            node.create_publisher(TwistStamped, f'{NS}/cmd_vel', COMMAND_QOS), keys['robot_7'])
    node.create_subscription(Proximity, f'{NS}/proximity', r.readings.append, SENSOR_QOS)
    node.create_subscription(Proximity, f'{SCAN_NS}/proximity', r.scan_readings.append,
                             SENSOR_QOS)
    node.create_subscription(String, f'{NS}/hw_status', r.statuses.append, STATUS_QOS)
    node.create_subscription(PoseStamped, f'{NS}/pose', r.poses.append, 10)
    r.proc, r.scan_proc = proc, scan
    try:
        assert r.spin_until(lambda: len(r.readings) >= 3 and len(r.scan_readings) >= 3,
                            timeout=60.0), proc.output() + scan.output()
        yield r
    finally:
        proc.stop()
        scan.stop()
        executor.shutdown()
        fake.destroy_node()
        node.destroy_node()
        context.try_shutdown()


def expected_activations(fake: FakeEpuck) -> list[float]:
    return rd.activations(rd.default_calibration(EPUCK), fake.ir_distances())


def test_readings_are_the_worlds_distances_through_the_calibration(rig: Rig) -> None:
    rig.spin_for(0.5)
    want = expected_activations(rig.fake)
    assert 0.5 < want[0] < 0.8 and want[7] == pytest.approx(want[0])   # the wall ahead
    assert want[3] == want[4] == 0.0                                     # open space behind
    msg = rig.readings[-1]
    assert msg.robot == 'robot_7' and list(msg.true_values) == []
    assert list(msg.values) == pytest.approx(want, abs=1e-6)
    steps = [m.step for m in rig.readings]
    assert steps == sorted(steps) and len(set(steps)) == len(steps)
    # The scan's IR beams (driver angles +-15, +-45, ...) land on the profile's bearings.
    assert list(rig.scan_readings[-1].values) == pytest.approx(want, abs=1e-6)


def test_commands_drive_the_robot_then_the_watchdog_stops_it(rig: Rig) -> None:
    before = len(rig.fake.twists)
    rig.drive(-0.05, 1.0)                    # backwards, away from the wall
    assert rig.spin_until(lambda: any(t == pytest.approx((-0.05, 0.0))
                                      for t in rig.fake.twists[before:]))
    assert rig.fake.x > START[0] + 0.01
    # No more commands: a zero twist within the watchdog's time.
    assert rig.spin_until(lambda: rig.fake.twists[-1] == (0.0, 0.0), timeout=10.0)
    assert rig.spin_until(lambda: rig.status()['watchdog_active']
                          and rig.status()['counters']['watchdog_stops'] >= 1)
    # The readings followed the move.
    rig.spin_for(0.3)
    assert list(rig.readings[-1].values) == pytest.approx(expected_activations(rig.fake),
                                                          abs=1e-6)


def test_only_the_robots_own_commands_drive_it(rig: Rig) -> None:
    before = len(rig.fake.twists)
    rig.drive(0.04, 0.6, key=None)
    rig.drive(0.04, 0.6, key=b'\x01' * 32)
    rig.send(1e308)
    assert rig.spin_until(lambda: rig.status()['counters']['unauthenticated_cmds'] >= 6
                          and rig.status()['counters']['rejected_cmds'] >= 1)
    assert all(t == (0.0, 0.0) for t in rig.fake.twists[before:])


def test_odometry_pose_in_the_arena_frame(rig: Rig) -> None:
    assert rig.spin_until(lambda: len(rig.poses) > 3)
    rig.spin_for(0.3)
    p = rig.poses[-1].pose
    yaw = 2 * math.atan2(p.orientation.z, p.orientation.w)
    assert (p.position.x, p.position.y) == pytest.approx((rig.fake.x, rig.fake.y), abs=1e-4)
    assert math.cos(yaw - rig.fake.theta) == pytest.approx(1.0, abs=1e-6)


def test_stale_readings_stop_the_robot_and_nothing_is_published(rig: Rig) -> None:
    rig.fake.publishing = False
    try:
        assert rig.spin_until(lambda: not rig.status()['link_up'])
        rig.spin_for(0.3)
        n = len(rig.readings)
        rig.drive(-0.05, 1.5)                # the learner still commands: not forwarded
        assert len(rig.readings) == n
        assert rig.fake.twists[-1] == (0.0, 0.0)
        assert rig.status()['counters']['stale_readings'] >= 1
    finally:
        rig.fake.publishing = True
    assert rig.spin_until(lambda: len(rig.readings) > n + 3)


def test_sigterm_stops_the_robot_and_exits_0(rig: Rig) -> None:
    def commanding(until, timeout: float) -> bool:
        """Command as a learner does until ``until()`` (the watchdog never fires)."""
        deadline = time.monotonic() + timeout
        while not until():
            if time.monotonic() > deadline:
                return False
            rig.send(-0.05)
            rig.spin_for(0.05)
        return True
    assert commanding(lambda: rig.fake.twists[-1] == pytest.approx((-0.05, 0.0)), 20.0)
    rig.proc.send_signal(signal.SIGTERM)
    # Commands keep coming while it exits: the zero twist can only be its exit stop.
    assert commanding(lambda: rig.proc.poll() is not None, 20.0)
    rig.spin_for(0.3)
    assert rig.proc.returncode == 0, rig.proc.output()
    assert rig.fake.twists[-1] == (0.0, 0.0)


@pytest.mark.parametrize('fault, extra, line', [
    (dict(wrong_type='ps3'), (), 'topic /bad/ps3 is published as std_msgs/msg/Float32, '
                                 'expected sensor_msgs/msg/Range after 15 s'),
    (dict(missing='ps5'), (), 'topic /bad/ps5 is not published by the driver (expected '
                              'sensor_msgs/msg/Range) after 15 s'),
    ({}, ('-p', 'cmd_vel_type:=TwistStamped'),
     'topic /bad/cmd_vel is subscribed as geometry_msgs/msg/Twist, expected '
     'geometry_msgs/msg/TwistStamped (set cmd_vel_type) after 15 s'),
])
def test_a_wrong_or_missing_topic_is_one_line(rclpy_context, tmp_path, fault, extra, line):
    fake = FakeEpuck('/bad', 'robot_9', 0.5, 0.5, 0.0, context=rclpy_context, **fault)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(fake)
    argv = [EXE, '--ros-args', '-r', '__ns:=/robot_9', '-p', 'driver:=epuck_ros2',
            '-p', 'namespace:=/bad', '-p', 'auth:=false', '-p', 'startup_timeout_s:=15.0',
            *extra]
    proc = helpers.RosProcess(argv, helpers.ros_subprocess_env(os.environ),
                              tmp_path / 'ros_robot.log')
    try:
        assert helpers.spin_until(executor, lambda: proc.poll() is not None, timeout=60.0)
        assert proc.returncode == 2
        out = [ln for ln in proc.output().splitlines() if ln.strip()]
        assert out == [f'ros_robot: error: invalid configuration: {line}'], out
    finally:
        proc.stop()
        executor.shutdown()
        fake.destroy_node()


def test_turtlebot3_scan_sectors_and_stamped_commands(rclpy_context, tmp_path):
    """The turtlebot3 preset: 8 sectors of a 360-beam scan (LDS zeros are nothing),
    commands as TwistStamped when the robot takes that (cmd_vel_type override)."""
    tb3 = load_profile('turtlebot3')
    fake = FakeTurtlebot3('/tb3_5', 0.3, 1.0, 0.0, stamped=True, context=rclpy_context)
    probe = Node('tb3_probe', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(fake)
    executor.add_node(probe)
    readings = []
    probe.create_subscription(Proximity, '/robot_5/proximity', readings.append, SENSOR_QOS)
    cmd = probe.create_publisher(TwistStamped, '/robot_5/cmd_vel', COMMAND_QOS)
    argv = [EXE, '--ros-args', '-r', '__ns:=/robot_5', '-p', 'backend:=ros',
            '-p', 'driver:=turtlebot3', '-p', 'namespace:=/tb3_5', '-p', 'auth:=false',
            '-p', 'cmd_vel_type:=TwistStamped', '-p', 'stale_s:=1.0', '-p', 'watchdog_s:=1.0']
    proc = helpers.RosProcess(argv, helpers.ros_subprocess_env(os.environ),
                              tmp_path / 'ros_robot_tb3.log')
    try:
        assert helpers.spin_until(executor, lambda: len(readings) >= 3, timeout=60.0), \
            proc.output()
        sectors = rd.ScanSectors.for_profile(tb3, rd.resolve('turtlebot3'))
        f32 = lambda v: float(np.float32(v))     # noqa: E731 - the message's float32 fields
        want = rd.activations(rd.default_calibration(tb3), sectors.distances(
            [f32(r) for r in fake.ranges()], 0.0, f32(math.radians(1)), f32(0.12), f32(3.5)))
        # The wall x = 0 is 0.3 m behind: 0.195 m from the body, seen by the rear sectors.
        assert want[3] == pytest.approx(0.35, abs=1e-3) == want[4]
        assert want[0] == want[7] == 0.0
        assert list(readings[-1].values) == pytest.approx(want, abs=1e-6)

        def command() -> bool:
            msg = TwistStamped()
            msg.twist.linear.x = 0.1
            cmd.publish(msg)
            executor.spin_once(timeout_sec=0.05)
            return bool(fake.twists) and fake.twists[-1] == pytest.approx((0.1, 0.0))
        assert helpers.spin_until(executor, command, timeout=20.0)
        proc.send_signal(signal.SIGINT)
        assert helpers.spin_until(executor, lambda: proc.poll() is not None, timeout=20.0)
        helpers.spin_until(executor, lambda: False, timeout=0.3)
        assert proc.returncode == 0 and fake.twists[-1] == (0.0, 0.0)   # stopped
    finally:
        proc.stop()
        executor.shutdown()
        fake.destroy_node()
        probe.destroy_node()


def test_ros_calibrate_records_the_reported_distances(rclpy_context, tmp_path):
    """ros_calibrate (its own process, answering its prompts on stdin) against the fake
    with a ring of obstacles at each distance: the file holds what the driver reported
    and ros_robot's loader maps those distances to the target activations."""
    fake = FakeEpuck('/cal', 'robot_0', 0.5, 0.5, 0.0, context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(fake)
    rings = [0.003, 0.011, 0.019, 0.052]    # what the driver reports at 0, 1, 2, 5 cm
    out, log = tmp_path / 'calib.yaml', tmp_path / 'ros_calibrate.log'
    exe = str(Path(get_package_prefix('hw_bridge')) / 'lib' / 'hw_bridge' / 'ros_calibrate')
    argv = [exe, '--driver', 'epuck_ros2', '--namespace', '/cal', '--output', str(out),
            '--distances', '0,1,2,5', '--samples', '5', '--robot-name', 'robot_0']
    reported = []
    with open(log, 'wb') as sink:
        proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=sink,
                                stderr=subprocess.STDOUT,
                                env=helpers.ros_subprocess_env(os.environ))
        try:
            for k, ring in enumerate(rings):
                assert helpers.spin_until(
                    executor, lambda: log.read_text().count('press Enter') > k, timeout=60.0), \
                    log.read_text()
                fake.ring = ring                  # the obstacles placed, then Enter
                reported.append(fake.ir_distances())
                proc.stdin.write(b'\n')
                proc.stdin.flush()
            assert helpers.spin_until(executor, lambda: proc.poll() is not None, timeout=60.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            executor.shutdown()
            fake.destroy_node()
    assert proc.returncode == 0, log.read_text()
    doc = __import__('yaml').safe_load(out.read_text())
    assert doc['backend'] == 'ros' and doc['distances_m'] == [0.0, 0.01, 0.02, 0.05]
    for i in range(8):
        assert doc['raw'][i] == pytest.approx([r[i] for r in reported], abs=1e-5)
    calib = rd.load_range_calibration(out, 8)
    for j, r in enumerate(reported):
        assert rd.activations(calib, r) == pytest.approx([doc['activations'][j]] * 8, abs=1e-3)
