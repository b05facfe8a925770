"""RViz2's TF view of a run: the sim bridge publishes /tf (tf2_msgs/TFMessage, vendored in
msgs/vendor/tf2_msgs where the wheels have none) with one transform per robot, parent
``arena``, child ``robot_<k>/base_link``, at the pose /tracking/poses gives for the step
whose stamp the transform carries; ``tf_frames.decode`` reads it back."""
from __future__ import annotations

import math
from typing import Any

import pytest

from test_bridge import context, domain, start, stamp_ns  # noqa: F401 (fixtures)

import helpers


def test_tf_has_every_robot_at_its_tracked_pose_in_the_arena_frame(start, context: Any) -> None:  # noqa: F811
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from swarm_msgs.msg import TrackedPoses
    from tf2_msgs.msg import TFMessage

    from swarm_pso_node.ros.tf_frames import decode as tf_decode
    from swarm_pso_node.ros import qos

    bridge, responder = start
    for k in range(3):
        responder(k)
    proc = bridge('robots:=3', 'bridge.startup_timeout:=60.0', 'bridge.step_timeout:=2.0')
    node = Node('tf_observer', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    poses: dict[int, Any] = {}
    frames: list[Any] = []
    node.create_subscription(TrackedPoses, qos.TRACKING,
                             lambda m: poses.__setitem__(stamp_ns(m), m), qos.TRACKING_QOS)
    node.create_subscription(TFMessage, qos.TF, frames.append, qos.TF_QOS)
    try:
        proc.wait_for_output(r'start: 3/3 robot\(s\) live', timeout=90)
        # /tf comes at most at 10 Hz wall; each must have its step's poses beside it.
        assert helpers.spin_until(
            ex, lambda: sum(stamp_ns(m.transforms[0]) in poses for m in frames) >= 5, 90), \
            (len(frames), len(poses))
        stamps = sorted(poses)
        period_ns = math.gcd(*(b - a for a, b in zip(stamps, stamps[1:])))   # one control step
        assert period_ns > 0
        checked = 0
        for msg in frames:
            assert len(msg.transforms) == 3                  # one per robot, every message
            decoded = tf_decode(msg)
            assert sorted(decoded) == [f'robot_{k}/base_link' for k in range(3)]
            t = stamp_ns(msg.transforms[0])
            # Every message carries the stamp of a control step (the observer's depth-2
            # /tracking/poses reader may have missed that step's poses under load).
            assert t % period_ns == 0 and all(stamp_ns(tr) == t for tr in msg.transforms), t
            if t not in poses:
                continue
            tracked = {p.name: p for p in poses[t].poses}
            for child, (parent, stamp, (x, y, th)) in decoded.items():
                p = tracked[child.split('/')[0]]
                assert parent == 'arena' and stamp == t
                assert math.isclose(x, p.x, abs_tol=1e-9) and math.isclose(y, p.y, abs_tol=1e-9)
                assert abs(math.remainder(th - p.theta, math.tau)) < 1e-9
            assert all(tr.transform.translation.z == 0.0 for tr in msg.transforms)
            checked += 1
        assert checked >= 5
    finally:
        ex.shutdown()
        node.destroy_node()


def test_pose_adapter_publishes_the_fresh_poses_on_tf(rclpy_context) -> None:
    """The hardware world: the pose adapter's /tf holds the robots it tracks, in its
    ``frame_id``, at the pose and stamp of its /tracking/poses message."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from swarm_msgs.msg import TrackedPoses
    from tf2_msgs.msg import TFMessage

    from hw_bridge.pose_adapter_node import PoseAdapter
    from swarm_pso_node.ros import qos
    from swarm_pso_node.ros.tf_frames import decode as tf_decode

    adapter = PoseAdapter(context=rclpy_context, parameter_overrides=[
        Parameter('robots', value=['robot_0', 'robot_1']),
        Parameter('topic_pattern', value='/mocap/{robot}/pose'),
        Parameter('rate_hz', value=20.0)])
    probe = Node('tf_pose_probe', context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(adapter)
    ex.add_node(probe)
    tracked: dict[int, Any] = {}
    frames: list[Any] = []
    probe.create_subscription(TrackedPoses, qos.TRACKING,
                              lambda m: tracked.__setitem__(stamp_ns(m), m), qos.TRACKING_QOS)
    probe.create_subscription(TFMessage, qos.TF, frames.append, qos.TF_QOS)
    pubs = {r: probe.create_publisher(PoseStamped, f'/mocap/{r}/pose', 10)
            for r in ('robot_0', 'robot_1')}
    where = {'robot_0': (0.25, -0.1, 0.5), 'robot_1': (-0.3, 0.2, -2.0)}

    def feed() -> bool:
        for r, (x, y, yaw) in where.items():
            msg = PoseStamped()
            msg.pose.position.x, msg.pose.position.y = x, y
            msg.pose.orientation.z, msg.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            pubs[r].publish(msg)
        return sum(len(m.transforms) == 2 and stamp_ns(m.transforms[0]) in tracked
                   for m in frames) >= 3
    try:
        assert helpers.spin_until(ex, feed, timeout=30.0), (len(frames), len(tracked))
        checked = 0
        for msg in frames:
            t = stamp_ns(msg.transforms[0])
            if len(msg.transforms) != 2 or t not in tracked:
                continue
            decoded = tf_decode(msg)
            assert sorted(decoded) == ['robot_0/base_link', 'robot_1/base_link']
            poses = {p.name: p for p in tracked[t].poses}
            for child, (parent, stamp, (x, y, th)) in decoded.items():
                name = child.split('/')[0]
                p = poses[name]
                assert parent == 'arena' and stamp == t
                assert (x, y) == (p.x, p.y) == where[name][:2]
                assert abs(math.remainder(th - p.theta, math.tau)) < 1e-9
                assert th == pytest.approx(where[name][2])
            checked += 1
        assert checked >= 3
    finally:
        ex.shutdown()
        probe.destroy_node()
        adapter.destroy_node()


def test_tf_is_throttled_and_only_sent_while_read() -> None:
    """``TfPublisher.due``: at most once per PERIOD_S of the given clock, and never while
    nobody subscribes (the clock is passed in: no timing in the test)."""
    from swarm_pso_node.ros import tf_frames

    class FakePub:
        readers = 0

        def get_subscription_count(self) -> int:
            return self.readers

    class FakeNode:
        def __init__(self) -> None:
            self.pub = FakePub()

        def create_publisher(self, *_args: Any) -> FakePub:
            return self.pub

    node = FakeNode()
    tf = tf_frames.TfPublisher(node)
    assert not tf.due(0.0)                            # nobody reads /tf
    node.pub.readers = 1
    assert not tf.due(0.05)                           # still inside the period of t=0
    assert tf.due(tf_frames.PERIOD_S)
    assert not tf.due(tf_frames.PERIOD_S + 0.05)
    assert tf.due(2 * tf_frames.PERIOD_S + 0.01)
    assert tf_frames.PERIOD_S == pytest.approx(0.1)   # ~10 Hz wall, as /swarm/markers
