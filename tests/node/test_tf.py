"""RViz2's TF view of a run: the sim bridge publishes /tf (tf2_msgs/TFMessage, vendored in
msgs/vendor/tf2_msgs where the wheels have none) with one transform per robot, parent
``arena``, child ``robot_<k>/base_link``, at the pose /tracking/poses gives for the step
whose stamp the transform carries; ``markers.tf_decode`` reads it back."""
from __future__ import annotations

import math
from typing import Any

from test_bridge import context, domain, start, stamp_ns  # noqa: F401 (fixtures)

import helpers


def test_tf_has_every_robot_at_its_tracked_pose_in_the_arena_frame(start, context: Any) -> None:  # noqa: F811
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from swarm_msgs.msg import TrackedPoses
    from tf2_msgs.msg import TFMessage

    from sim_bridge.markers import tf_decode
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
