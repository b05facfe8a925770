"""Tracking adapter: per-robot PoseStamped (mocap / camera) -> /tracking/poses.

Motion-capture and camera trackers usually publish one geometry_msgs/PoseStamped per
rigid body (e.g. vrpn_mocap: ``/vrpn_mocap/<body>/pose``; OptiTrack/mocap4r2 drivers
similarly). This node subscribes one topic per robot, built from ``topic_pattern``
with ``{robot}`` replaced by the robot's name, keeps the newest pose of each robot
(yaw from the quaternion), and publishes swarm_msgs/TrackedPoses on ``output_topic``
at ``rate_hz`` with every robot whose pose is at most ``stale_s`` old (by arrival
time, since trackers stamp with their own clocks). Nothing is published while no robot
is fresh. Non-finite poses and zero quaternions are dropped and counted.

Parameters: ``robots`` (string array) or ``num_robots`` (robot_0..robot_{n-1}),
``topic_pattern`` (default ``/{robot}/pose``), ``output_topic`` (``/tracking/poses``),
``rate_hz`` (10), ``stale_s`` (0.5), ``frame_id`` (``arena``), ``keys_file``.

Authentication (``swarm_pso_node/links.py``): with ``keys_file`` (the run's keys) every
message carries this node's session (drawn at start) and one tag per robot of
``robots``, in that order (robot index order: robot_k's tag is the k-th), under that
robot's track key; a learner with ``auth`` uses only poses whose own tag verifies.
Without ``keys_file`` the poses go out untagged (a warning says so) and such learners
drop and count them.

The same fresh poses go out as TF frames on ``/tf`` for RViz2 (``ros/tf_frames.py``:
``frame_id`` -> ``<robot>/base_link``, 10 Hz wall at most, only while someone subscribes).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import rclpy
from swarm_pso_node.ros.node_main import run_node
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.exceptions import (ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from swarm_msgs.msg import RobotPose2D, TrackedPoses
from swarm_pso_node import auth, keyring, links
from swarm_pso_node.ros.cdr import stamp_of
from swarm_pso_node.ros.qos import TRACKING, TRACKING_QOS
from swarm_pso_node.ros import tf_frames

_NAME_CHARS = set('abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_')


class ConfigError(ValueError):
    pass


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Rotation about z (rad, in (-pi, pi]) of a quaternion; ValueError if degenerate."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError('degenerate quaternion')
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@dataclass
class _Latest:
    x: float
    y: float
    theta: float
    received: float   # time.monotonic()


class PoseAdapter(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('pose_adapter', **kwargs)
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    def _setup(self) -> None:
        d = self.declare_parameter
        d('robots', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING_ARRAY, read_only=True,
            description='robot names (or set num_robots)'))
        d('num_robots', 0, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER, read_only=True,
            description='robot_0..robot_{n-1} when robots is not set',
            integer_range=[IntegerRange(from_value=0, to_value=1000, step=0)]))
        d('topic_pattern', '/{robot}/pose', ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True,
            description='PoseStamped topic per robot; {robot} is replaced by the name'))
        d('output_topic', TRACKING, ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True))
        d('rate_hz', 10.0, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE, read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=1000.0, step=0.0)]))
        d('stale_s', 0.5, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE, read_only=True,
            description='drop poses older than this (arrival time), s',
            floating_point_range=[FloatingPointRange(from_value=0.001, to_value=60.0, step=0.0)]))
        d('frame_id', 'arena', ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True))
        d('keys_file', '', ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True,
            description="the run's keys (auth.py format, mode 0600): tag the poses"))

        try:
            robots = self.get_parameter('robots').value
        except ParameterUninitializedException:
            robots = None
        n = int(self.get_parameter('num_robots').value)
        if robots is None or len(robots) == 0:
            if n <= 0:
                raise ConfigError('set robots (names) or num_robots (> 0)')
            robots = [f'robot_{k}' for k in range(n)]
        robots = [str(r) for r in robots]
        if len(set(robots)) != len(robots) or any(not r or set(r) - _NAME_CHARS
                                                  for r in robots):
            raise ConfigError(f'robots must be distinct names of [A-Za-z0-9_], got {robots}')
        pattern = str(self.get_parameter('topic_pattern').value)
        if '{robot}' not in pattern:
            raise ConfigError(f"topic_pattern must contain '{{robot}}', got {pattern!r}")
        self.robots = robots
        self.session = keyring.new_session()
        self.track_keys = self._track_keys(str(self.get_parameter('keys_file').value).strip())
        self.stale_s = float(self.get_parameter('stale_s').value)
        self.frame_id = str(self.get_parameter('frame_id').value)
        self.latest: dict[str, _Latest] = {}
        self.rejected = 0
        for robot in robots:
            # Best effort subscribes to both reliable and best-effort tracker publishers.
            self.create_subscription(PoseStamped, pattern.replace('{robot}', robot),
                                     lambda msg, r=robot: self._on_pose(r, msg),
                                     qos_profile_sensor_data)
        self.pub = self.create_publisher(TrackedPoses,
                                         str(self.get_parameter('output_topic').value),
                                         TRACKING_QOS)
        self.tf = tf_frames.TfPublisher(self)
        self.create_timer(1.0 / float(self.get_parameter('rate_hz').value), self._publish)
        self.get_logger().info(f'tracking {len(robots)} robots from '
                               f'{pattern.replace("{robot}", robots[0])}, ...')

    def _track_keys(self, keys_file: str) -> list[bytes] | None:
        if not keys_file:
            self.get_logger().warning('no keys_file: poses go out untagged (learners with '
                                      'auth drop them)')
            return None
        try:
            ring = auth.load_own(keys_file, 'tracker')      # keys/tracker.keys
            return [ring.track(r) for r in self.robots]
        except auth.KeysError as exc:
            raise ConfigError(str(exc)) from None

    def _on_pose(self, robot: str, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        try:
            if not (math.isfinite(p.x) and math.isfinite(p.y)):
                raise ValueError('non-finite position')
            theta = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        except ValueError:
            self.rejected += 1
            return
        self.latest[robot] = _Latest(p.x, p.y, theta, time.monotonic())

    def fresh_poses(self, now: float) -> list[RobotPose2D]:
        return [RobotPose2D(name=robot, x=pose.x, y=pose.y, theta=pose.theta)
                for robot in self.robots
                if (pose := self.latest.get(robot)) is not None
                and now - pose.received <= self.stale_s]

    def _publish(self) -> None:
        poses = self.fresh_poses(time.monotonic())
        if not poses:
            return
        msg = TrackedPoses(poses=poses)
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.frame_id
        msg.session = list(self.session)
        if self.track_keys is not None:
            data = links.poses_bytes(stamp_of(msg.header.stamp), [p.name for p in poses],
                                     [(p.x, p.y, p.theta) for p in poses])
            msg.tags = list(links.poses_tags(self.track_keys, self.session, data))
        self.pub.publish(msg)
        if self.tf.due(time.monotonic()):
            frames = tf_frames.build([p.name for p in poses], self.frame_id)
            stamp = msg.header.stamp
            self.tf.publish(tf_frames.fill(frames, stamp.sec, stamp.nanosec,
                                           [(p.x, p.y, p.theta) for p in poses]))



def main(args: list[str] | None = None) -> int:
    return run_node('pose_adapter', PoseAdapter, rclpy.spin, config_errors=(ConfigError,), args=args)


if __name__ == '__main__':
    sys.exit(main())
