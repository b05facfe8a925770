"""Adapter of one robot that has its own ROS 2 driver (``backend: ros`` in robots.yaml).

Run one per robot, in the robot's learner namespace, naming the driver's preset and
namespace::

    ros_robot --ros-args -r __ns:=/robot_0 -p driver:=epuck_ros2 -p namespace:=/epuck0 \\
        -p keys_file:=RUN/keys/bridge_robot_0.keys

Learner side: the same topics, parameters and authentication as the serial hw_bridge
(``learner_side.py``): publishes ``proximity`` once per ``control_period`` (activations in
the profile's order, wall-clock stamp, ``step`` counting readings), takes the learner's
authenticated ``cmd_vel`` (geometry_msgs/TwistStamped), publishes ``hw_status`` (JSON,
latched) every second: ``robot``, ``backend`` (``ros``), ``driver``, ``namespace``,
``link_up`` (all readings fresh), ``step``, ``watchdog_active``, ``twist``,
``counters`` {``published``, ``rejected_cmds``, ``unauthenticated_cmds``,
``invalid_readings``, ``frame_mismatches``, ``stale_readings``, ``watchdog_stops``},
``last_error``.

Driver side (``ros_driver.py`` holds the presets and every decision): subscribes the
preset's Range topics or LaserScan (best effort, so reliable and best-effort drivers
both match), publishes geometry_msgs/Twist (or TwistStamped, ``cmd_vel_type``) on the
driver's ``cmd_vel``; with ``odom_pose`` it turns the driver's Odometry into a
PoseStamped ``pose`` in the arena frame (start pose ``odom_origin_x/y/theta``), which
``pose_adapter`` gathers into ``/tracking/poses``; odometry drifts, so this is a
fallback for trackers. Overrides of the preset: ``sensors``, ``range_topics``,
``range_frames``, ``scan_topic``, ``scan_frame``, ``odom_topic``, ``odom_frame``,
``base_frame``, ``cmd_vel_topic``, ``cmd_vel_type``, ``scan_offset``,
``sector_width_deg``, ``profile``.

Start-up check: every driver topic must be published (or, for ``cmd_vel``, subscribed)
with the expected type within ``startup_timeout_s``, else the node exits 2 with one line
naming the topic and the type it expects. Safety: the robot is sent a zero twist when no
learner command came for ``watchdog_s``, when the readings are older than ``stale_s``,
and at exit (SIGINT/SIGTERM: zero twist, acknowledged or ``STOP_WAIT_S``, exit 0).
"""
from __future__ import annotations

import json
import math
import signal
import sys
import threading
import time
from typing import Any

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import LaserScan, Range
from std_msgs.msg import String
from swarm_msgs.msg import Proximity
from swarm_pso_node.learning.robot_profile import RobotProfile, load_profile
from swarm_pso_node.ros.node_main import run_node
from swarm_pso_node.ros.qos import COMMAND_QOS, SENSOR_QOS, STATUS_QOS
from swarm_pso_node.ros import qos

from . import ros_driver as rd
from .learner_side import (ConfigError, LearnerWatch, Link, declare_common,
                           declare_learner_timeout, robot_keys, robot_name, string)
from .pose_adapter_node import yaw_from_quaternion
from .protocol import CalibrationError

STOP_WAIT_S = 1.0          # longest wait at exit for the driver to acknowledge the stop
STOP_REPEAT_S = 1.0        # while stopped, the zero twist is repeated this often
DRIVER_CMD_QOS = QoSProfile(depth=1)    # reliable, volatile: what rclcpp drivers default to
_PY_TYPES = {rd.RANGE: Range, rd.SCAN: LaserScan, rd.ODOMETRY: Odometry, rd.TWIST: Twist,
             rd.TWIST_STAMPED: TwistStamped}


def _declare(node: Node, name: str, default: Any, description: str) -> Any:
    if isinstance(default, str):
        descriptor = string(description)
    elif isinstance(default, bool):
        descriptor = ParameterDescriptor(type=ParameterType.PARAMETER_BOOL,
                                         description=description, read_only=True)
    else:
        # Dynamically typed: `-p odom_origin_x:=1` (from a robots file) arrives as an integer.
        value = node.declare_parameter(name, default, ParameterDescriptor(
            dynamic_typing=True, description=description, read_only=True)).value
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ConfigError(f'{name} must be a number, got {value!r}')
        return float(value)
    return node.declare_parameter(name, default, descriptor).value


class RosRobot(Node):
    """The learner's contract on top of a robot's own ROS 2 driver."""

    def __init__(self, *, stop: threading.Event | None = None, **kwargs: Any) -> None:
        super().__init__('ros_robot', **kwargs)
        self.stop_event = stop or threading.Event()
        self.cmd_pub = None
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    # ----- configuration -------------------------------------------------------------
    def _setup(self) -> None:
        common = declare_common(self)
        d = self.declare_parameter
        backend = d('backend', 'ros', string('must be ros')).value
        if backend != 'ros':
            raise ConfigError(f"backend must be 'ros' for ros_robot, got {backend!r} (serial "
                              'robots run hw_bridge)')
        driver = str(d('driver', '', string(
            'driver preset', 'one of: ' + ', '.join(sorted(rd.PRESETS)))).value).strip()
        if not driver:
            raise ConfigError(f"driver is required (one of {', '.join(sorted(rd.PRESETS))})")
        self.namespace_ = str(d('namespace', '', string(
            "the driver's namespace ('' or / : root)")).value).strip()
        overrides = {}
        for key, kind in rd.OVERRIDES.items():
            if kind is float:
                overrides[key] = _declare(self, key, -1.0 if key == 'scan_offset' else 0.0,
                                          f'override of the preset ({key})')
            else:
                overrides[key] = d(key, '', ParameterDescriptor(
                    dynamic_typing=True, read_only=True,
                    description=f"override of the preset's {key} (empty: the preset's)")).value
        # Floats at their "use the preset's" value are no override.
        overrides = {k: v for k, v in overrides.items()
                     if not (k == 'scan_offset' and v < 0) and not (k == 'sector_width_deg'
                                                                    and v == 0)}
        try:
            self.preset = rd.resolve(driver, overrides)
            self.profile: RobotProfile = load_profile(self.preset.profile)
            rd.check_profile(self.preset, self.profile)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        calibration = str(d('calibration', '', string(
            'calibration YAML: driver distances at known distances (empty: linear over '
            'the profile ir_range)')).value).strip()
        try:
            self.calibration = (rd.load_range_calibration(calibration, self.profile.n_sensors)
                                if calibration else rd.default_calibration(self.profile))
        except CalibrationError as exc:
            raise ConfigError(str(exc)) from None
        self.stale_s = _declare(self, 'stale_s', 0.5,
                                'stop and publish nothing when a reading is older, s')
        self.startup_timeout_s = _declare(self, 'startup_timeout_s', 30.0,
                                          'wait this long for the driver topics, s')
        self.odom_pose = _declare(self, 'odom_pose', False,
                                  'publish pose (PoseStamped) from the driver odometry')
        self.origin = rd.OdomPose(*(_declare(self, f'odom_origin_{k}', 0.0,
                                             f'start pose in the arena, {k}')
                                    for k in ('x', 'y', 'theta')))
        self.period = float(common['control_period'])
        self.watchdog_s = float(common['watchdog_s'])
        if self.watchdog_s < self.period or self.stale_s < self.period:
            raise ConfigError(f'watchdog_s ({self.watchdog_s}) and stale_s ({self.stale_s}) '
                              f'must be >= control_period ({self.period})')
        if self.startup_timeout_s <= 0:
            raise ConfigError('startup_timeout_s must be > 0')
        self.robot = robot_name(self, common['robot_name'])
        self.key, status_check = robot_keys(bool(common['auth']),
                                            str(common['keys_file']).strip(), self.robot,
                                            float(common['max_clock_skew_s']))
        self.link_side = Link(self.robot, self.key)             # session drawn per start

        self.counters = dict(published=0, rejected_cmds=0, unauthenticated_cmds=0, replayed_cmds=0,
                             invalid_readings=0, frame_mismatches=0, stale_readings=0,
                             watchdog_stops=0)
        self.learner = LearnerWatch(self, self.robot, declare_learner_timeout(self),
                                    status_check, self.counters)
        self.learner.link = self.link_side      # liveness by accepted commands
        self.last_error = ''
        self._warned: set[str] = set()
        self.step = 0
        self.readings = rd.Readings(self.profile.n_sensors)
        self.watchdog = rd.Watchdog(self.watchdog_s, self.stale_s)
        self.sectors = rd.ScanSectors.for_profile(self.profile, self.preset)
        self.sent: tuple[float, float] | None = None
        self._last_zero = 0.0
        self._was_fresh = False

        self._wait_for_driver()
        self._open_driver()
        self.pub = self.create_publisher(Proximity, qos.PROXIMITY, SENSOR_QOS)
        self.status_pub = self.create_publisher(String, qos.HW_STATUS, STATUS_QOS)
        self.create_subscription(TwistStamped, qos.CMD_VEL, self._on_cmd, COMMAND_QOS)
        self.create_timer(self.period, self._tick)
        self.create_timer(1.0, self._publish_status)
        p = self.preset
        self.get_logger().info(
            f'{self.robot}: driver {p.name} in {self.namespace_ or "/"} ({p.sensors}: '
            f'{", ".join(self.sensor_topics())}; {self.cmd_topic} {p.cmd_vel_type}), profile '
            f'{self.profile.name}, calibration {self.calibration.source}, period '
            f'{self.period} s, watchdog {self.watchdog_s} s, stale {self.stale_s} s')

    # ----- the driver's topics -----------------------------------------------------------
    def sensor_topics(self) -> list[str]:
        p = self.preset
        names = p.range_topics if p.sensors == 'range' else (p.scan_topic,)
        return [rd.topic(self.namespace_, n) for n in names]

    @property
    def cmd_topic(self) -> str:
        return rd.topic(self.namespace_, self.preset.cmd_vel_topic)

    def expected(self) -> list[tuple[str, str, str]]:
        """(topic, type, 'published' | 'subscribed') the driver must offer."""
        p = self.preset
        kind = rd.RANGE if p.sensors == 'range' else rd.SCAN
        out = [(t, kind, 'published') for t in self.sensor_topics()]
        if self.odom_pose:
            out.append((rd.topic(self.namespace_, p.odom_topic), rd.ODOMETRY, 'published'))
        out.append((self.cmd_topic, rd.CMD_TYPES[p.cmd_vel_type], 'subscribed'))
        return out

    def _problem(self, topic: str, want: str, how: str) -> tuple[bool, str] | None:
        """(missing, line) of a driver topic that is not as expected, else None."""
        infos = (self.get_publishers_info_by_topic(topic) if how == 'published'
                 else self.get_subscriptions_info_by_topic(topic))
        infos = [i for i in infos if i.node_name != self.get_name()
                 or i.node_namespace != self.get_namespace()]
        if not infos:
            return True, f'topic {topic} is not {how} by the driver (expected {want})'
        types = sorted({i.topic_type for i in infos})
        if want not in types:
            return False, (f'topic {topic} is {how} as {", ".join(types)}, expected {want}'
                           + (' (set cmd_vel_type)' if how == 'subscribed' else ''))
        return None

    def _wait_for_driver(self) -> None:
        """Wait until every driver topic is there with its type (one line if not)."""
        deadline = time.monotonic() + self.startup_timeout_s
        while True:
            problems = [found for t, want, how in self.expected()
                        if (found := self._problem(t, want, how)) is not None]
            if not problems:
                return
            if self.stop_event.is_set():
                raise KeyboardInterrupt
            if time.monotonic() >= deadline:
                # A wrong type is certain; a missing topic may only be undiscovered yet.
                problems.sort(key=lambda found: found[0])
                more = f' (and {len(problems) - 1} more)' if len(problems) > 1 else ''
                raise ConfigError(f'{problems[0][1]} after {self.startup_timeout_s:g} s{more}')
            self.stop_event.wait(0.1)

    def _open_driver(self) -> None:
        p = self.preset
        if p.sensors == 'range':
            for i, t in enumerate(self.sensor_topics()):
                self.create_subscription(Range, t, lambda m, i=i: self._on_range(i, m),
                                         qos_profile_sensor_data)
        else:
            self.create_subscription(LaserScan, self.sensor_topics()[0], self._on_scan,
                                     qos_profile_sensor_data)
        if self.odom_pose:
            self.pose_pub = self.create_publisher(PoseStamped, 'pose', 10)
            self.create_subscription(Odometry, rd.topic(self.namespace_, p.odom_topic),
                                     self._on_odom, qos_profile_sensor_data)
        self.cmd_type = _PY_TYPES[rd.CMD_TYPES[p.cmd_vel_type]]
        self.cmd_pub = self.create_publisher(self.cmd_type, self.cmd_topic, DRIVER_CMD_QOS)

    def _frame(self, frame: str, expected: str, what: str) -> None:
        if not rd.frame_matches(frame, expected):
            self.counters['frame_mismatches'] += 1
            self._warn_once(f'frame:{what}', f'{what}: frame {frame!r}, the preset expects '
                                             f'{expected!r} (check the namespace and override)')

    def _warn_once(self, key: str, text: str) -> None:
        self.last_error = text
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def _on_range(self, index: int, msg: Range) -> None:
        d = rd.range_distance(msg.range)
        if d is None:
            self.counters['invalid_readings'] += 1
            return
        if self.preset.range_frames:
            self._frame(msg.header.frame_id, self.preset.range_frames[index],
                        self.sensor_topics()[index])
        self.readings.update(index, d, time.monotonic())

    def _on_scan(self, msg: LaserScan) -> None:
        self._frame(msg.header.frame_id, self.preset.scan_frame, self.sensor_topics()[0])
        try:
            d = self.sectors.distances(msg.ranges, msg.angle_min, msg.angle_increment,
                                       msg.range_min, msg.range_max)
        except ValueError as exc:
            self.counters['invalid_readings'] += 1
            self._warn_once('scan', f'{self.sensor_topics()[0]}: {exc}')
            return
        self.readings.update_all(d, time.monotonic())

    def _on_odom(self, msg: Odometry) -> None:
        self._frame(msg.header.frame_id, self.preset.odom_frame, 'odom')
        self._frame(msg.child_frame_id, self.preset.base_frame, 'odom child')
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        try:
            yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        except ValueError:
            self.counters['invalid_readings'] += 1
            return
        x, y, theta = self.origin.arena(p.x, p.y, yaw)
        out = PoseStamped()
        out.header.stamp = self.get_clock().now().to_msg()
        out.header.frame_id = 'arena'
        out.pose.position.x, out.pose.position.y = x, y
        out.pose.orientation.z = math.sin(theta / 2)
        out.pose.orientation.w = math.cos(theta / 2)
        self.pose_pub.publish(out)

    # ----- learner side --------------------------------------------------------------
    def _on_cmd(self, msg: TwistStamped) -> None:
        twist = self.link_side.accept(msg, self.profile, self.counters)
        if twist is None:
            return
        now = time.monotonic()
        self.watchdog.command(rd.driver_twist(*twist, self.profile), now)
        out, stopped = self.watchdog.output(now)
        if not stopped:
            self._send(out)

    def _tick(self) -> None:
        now = time.monotonic()
        values = self.readings.snapshot(now, self.stale_s)
        if values is not None:
            self.watchdog.reading(now)
            self.pub.publish(self.link_side.reading(self.step,
                                                    rd.activations(self.calibration, values),
                                                    time.time_ns()))
            self.step += 1
            self.counters['published'] += 1
        elif self._was_fresh:
            self.counters['stale_readings'] += 1
            topics = self.sensor_topics()
            stale = ([topics[i] for i in self.readings.stale(now, self.stale_s)]
                     if self.preset.sensors == 'range' else topics)
            self._warn_once('stale', f'readings older than {self.stale_s} s from '
                            f'{", ".join(stale[:3])}: nothing published, robot stopped')
            self._warned.discard('stale')   # warn again the next time they go stale
        self._was_fresh = values is not None
        out, stopped = self.watchdog.output(now)
        if stopped:
            self.counters['watchdog_stops'] = self.watchdog.stops
            if self.sent != (0.0, 0.0) or now - self._last_zero >= STOP_REPEAT_S:
                self._last_zero = now
                self._send((0.0, 0.0))

    def _send(self, twist: tuple[float, float]) -> None:
        msg = self.cmd_type()
        body = msg.twist if isinstance(msg, TwistStamped) else msg
        if isinstance(msg, TwistStamped):
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self.preset.base_frame
        body.linear.x, body.angular.z = float(twist[0]), float(twist[1])
        self.cmd_pub.publish(msg)
        self.sent = twist

    # ----- status --------------------------------------------------------------------
    def status(self) -> dict:
        now = time.monotonic()
        return {'robot': self.robot, 'backend': 'ros', 'driver': self.preset.name,
                'namespace': self.namespace_ or '/', 'step': self.step,
                'link_up': self.readings.snapshot(now, self.stale_s) is not None,
                'watchdog_active': self.watchdog.stopped,
                'twist': list(self.sent) if self.sent is not None else None,
                'counters': dict(self.counters), 'last_error': self.last_error}

    def _publish_status(self) -> None:
        self.status_pub.publish(String(data=json.dumps(self.status(), sort_keys=True)))

    def shutdown(self) -> None:
        """Stop the robot (exit path; never raises)."""
        if self.cmd_pub is None:
            return
        try:
            self._send((0.0, 0.0))
            if not self.cmd_pub.wait_for_all_acked(Duration(seconds=STOP_WAIT_S)):
                print(f'ros_robot: {self.robot}: the stop on {self.cmd_topic} was not '
                      f'acknowledged within {STOP_WAIT_S} s', file=sys.stderr, flush=True)
        except Exception as exc:  # noqa: BLE001 - the context may be gone already
            print(f'ros_robot: {self.robot}: could not send the stop on {self.cmd_topic}: '
                  f'{exc}', file=sys.stderr, flush=True)


def _spin(node: RosRobot) -> int:
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        next_check = 0.0
        while not node.stop_event.is_set():
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_check:
                if node.learner.finished():     # the run is over for this robot
                    break
                next_check = time.monotonic() + 0.5
    finally:
        executor.remove_node(node)
    return 0


def main(args: list[str] | None = None) -> int:
    stop = threading.Event()

    def make() -> RosRobot:
        # Our own handlers (after run_node's): the stop must go out while the context
        # is still valid, so SIGINT/SIGTERM only end the spin.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda _s, _f: stop.set())
        return RosRobot(stop=stop)

    return run_node('ros_robot', make, _spin, cleanup=RosRobot.shutdown,
                    config_errors=(ConfigError,), args=args, own_signals=True)


if __name__ == '__main__':
    sys.exit(main())
