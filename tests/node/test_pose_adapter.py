"""pose_adapter: per-robot PoseStamped -> /tracking/poses (in-process, private context)."""
from __future__ import annotations

import math
import time

import pytest

import helpers

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from swarm_msgs.msg import TrackedPoses  # noqa: E402
from swarm_pso_node.ros.qos import TRACKING_QOS  # noqa: E402

from hw_bridge.pose_adapter_node import ConfigError, PoseAdapter, yaw_from_quaternion  # noqa: E402


def test_yaw_from_quaternion() -> None:
    for yaw in (-3.0, -1.0, 0.0, 0.5, 2.0, math.pi):
        q = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        assert math.isclose(math.cos(yaw_from_quaternion(*q)), math.cos(yaw), abs_tol=1e-9)
        assert math.isclose(math.sin(yaw_from_quaternion(*q)), math.sin(yaw), abs_tol=1e-9)
    # unnormalised quaternions are normalised
    assert yaw_from_quaternion(0, 0, 2 * math.sin(0.25), 2 * math.cos(0.25)) == \
        pytest.approx(0.5)
    with pytest.raises(ValueError):
        yaw_from_quaternion(0, 0, 0, 0)


def test_adapter_publishes_fresh_poses_and_drops_stale(rclpy_context, tmp_path) -> None:
    from swarm_pso_node import keyring, links
    from swarm_pso_node.ros.cdr import stamp_of
    rings = keyring.generate(2)
    keys = rings['tracker'].tracks
    adapter = PoseAdapter(context=rclpy_context, parameter_overrides=[
        Parameter('robots', value=['robot_0', 'robot_1']),
        Parameter('topic_pattern', value='/mocap/{robot}/pose'),
        Parameter('output_topic', value='/tracking/poses_test'),
        Parameter('rate_hz', value=20.0), Parameter('stale_s', value=0.3),
        Parameter('keys_file', value=str(keyring.write_all(tmp_path, rings)['tracker']))])
    probe = Node('pose_probe', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(adapter)
    executor.add_node(probe)
    got: list[TrackedPoses] = []
    probe.create_subscription(TrackedPoses, '/tracking/poses_test', got.append, TRACKING_QOS)
    pubs = {r: probe.create_publisher(PoseStamped, f'/mocap/{r}/pose', 10)
            for r in ('robot_0', 'robot_1')}

    def pose(x: float, yaw: float) -> PoseStamped:
        msg = PoseStamped()
        msg.pose.position.x, msg.pose.position.y = x, -x
        msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        return msg

    try:
        def both() -> bool:
            pubs['robot_0'].publish(pose(1.0, 0.5))
            pubs['robot_1'].publish(pose(2.0, -1.0))
            return bool(got) and len(got[-1].poses) == 2
        assert helpers.spin_until(executor, both, timeout=10.0)
        by_name = {p.name: p for p in got[-1].poses}
        assert by_name['robot_0'].x == 1.0 and by_name['robot_0'].y == -1.0
        assert by_name['robot_0'].theta == pytest.approx(0.5)
        assert by_name['robot_1'].theta == pytest.approx(-1.0)
        # Each robot's tag verifies under its track key (from its own key file), not another's.
        m = got[-1]
        data = links.poses_bytes(stamp_of(m.header.stamp), [p.name for p in m.poses],
                                 [(p.x, p.y, p.theta) for p in m.poses])
        session, tags = bytes(m.session), bytes(m.tags)
        assert links.pose_tag_ok(keys['robot_0'], 0, session, tags, data)
        assert links.pose_tag_ok(keys['robot_1'], 1, session, tags, data)
        assert not links.pose_tag_ok(keys['robot_0'], 1, session, tags, data)
        # a non-finite pose is rejected; robot_1 goes silent and becomes stale
        start = time.monotonic()
        late: list[TrackedPoses] = []
        while time.monotonic() < start + 1.2:
            pubs['robot_0'].publish(pose(math.nan, 0.0))
            pubs['robot_0'].publish(pose(1.5, 0.0))
            tick = time.monotonic()
            while time.monotonic() < tick + 0.05:     # drain callbacks between publishes
                executor.spin_once(timeout_sec=0.01)
            if time.monotonic() > start + 0.8 and got:
                late.append(got[-1])
        assert late and all([p.name for p in m.poses] == ['robot_0'] for m in late[-3:])
        assert got[-1].poses[0].x == 1.5
        assert adapter.rejected >= 1
    finally:
        executor.shutdown()
        probe.destroy_node()
        adapter.destroy_node()


def test_adapter_rejects_bad_parameters(rclpy_context) -> None:
    with pytest.raises(ConfigError):
        PoseAdapter(context=rclpy_context)                     # no robots
    with pytest.raises(ConfigError):
        PoseAdapter(context=rclpy_context, parameter_overrides=[
            Parameter('num_robots', value=2), Parameter('topic_pattern', value='/pose')])
