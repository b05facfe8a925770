"""Every swarm_msgs message type survives a trip between two processes, field by field."""

from __future__ import annotations

from typing import Any

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

import helpers
from swarm_bringup.ros2cli.common import message_to_dict

EXPECTED_TYPES = {'BridgeStatus', 'Candidate', 'LearnerStatus', 'PersonalBests',
                  'Proximity', 'RangeBearing', 'RobotPose2D', 'TrackedPoses'}
SEED = 3


def _type_name(cls: type) -> str:
    return f'swarm_msgs/msg/{cls.__name__}'


def test_every_swarm_message_roundtrips(rclpy_context: Any, ros_process: Any) -> None:
    classes = helpers.message_types('swarm_msgs')
    assert EXPECTED_TYPES <= {c.__name__ for c in classes}

    topics = {cls: f'/roundtrip/{cls.__name__.lower()}' for cls in classes}
    pub = ros_process(helpers.python_argv(
        helpers.TESTS_DIR / 'publisher.py', '--transient-local', '--rate', '5',
        '--seed', str(SEED),
        *[a for cls, t in topics.items() for a in ('--pub', f'{t}={_type_name(cls)}')]),
        name='publisher')
    pub.wait_for_output('^ready$')

    # Same QoS as the publisher: transient-local, so the latest sample arrives on match.
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node = Node('roundtrip_receiver', context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    received: dict[type, Any] = {}
    try:
        for cls, topic in topics.items():
            node.create_subscription(cls, topic,
                                     lambda msg, cls=cls: received.setdefault(cls, msg), qos)
        assert helpers.spin_until(executor, lambda: len(received) == len(topics), 30.0), (
            f'missing: {sorted(c.__name__ for c in topics if c not in received)}\n'
            f'{pub.output()}')
    finally:
        executor.shutdown()
        node.destroy_node()

    for cls, msg in received.items():
        expected = helpers.fill_message(cls, SEED)
        assert message_to_dict(msg) == message_to_dict(expected), cls.__name__
        assert msg == expected, cls.__name__
        # The filler must really leave the defaults, or the check above proves little.
        assert message_to_dict(expected) != message_to_dict(cls()), cls.__name__
