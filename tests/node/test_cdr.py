"""The hot-path CDR codecs agree with rclpy's own (de)serialiser."""
import array
import struct

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from swarm_msgs.msg import Proximity

from swarm_pso_node.cdr import TwistStampedTemplate, parse_proximity, stamp_seconds


@pytest.mark.parametrize('robot,frame,n,m', [('robot_0', 'robot_0/base_link', 9, 9),
                                             ('robot_12', 'f', 8, 0), ('r', '', 1, 1),
                                             ('robot_123', 'abc', 0, 0)])
def test_parse_proximity_matches_deserialize(robot, frame, n, m):
    rng = np.random.default_rng(n)
    msg = Proximity(robot=robot, step=2**40 + 7)
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12345, 678_000_001
    msg.values = array.array('d', rng.uniform(0, 1, n))
    msg.true_values = array.array('d', rng.uniform(0, 1, m))
    data = bytes(serialize_message(msg))
    stamp, step, values, true = parse_proximity(data)
    back = deserialize_message(data, Proximity)
    assert step == back.step
    assert stamp_seconds(stamp) == pytest.approx(12345.678000001)
    assert values.tolist() == list(back.values) and true.tolist() == list(back.true_values)


def test_truncated_proximity_is_an_error():
    msg = Proximity(robot='robot_0')
    msg.values = array.array('d', [0.5] * 9)
    data = bytes(serialize_message(msg))
    with pytest.raises((ValueError, Exception)):
        parse_proximity(data[:-20])


def test_twist_template_serialises_like_rclpy():
    tpl = TwistStampedTemplate('robot_3/base_link')
    msg = TwistStamped()
    msg.header.frame_id = 'robot_3/base_link'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 128_000_000
    msg.twist.linear.x, msg.twist.angular.z = 0.125, -2.5
    stamp = bytes(serialize_message(msg))[4:12]
    # Compare decoded fields: CDR padding bytes are not initialised by the serialiser.
    back = deserialize_message(tpl.set(stamp, 0.125, -2.5), TwistStamped)
    assert back == msg


@pytest.mark.parametrize('frame', ['', 'a', 'robot_10/base_link', 'x' * 13])
def test_parse_twist_stamped_matches_deserialize(frame):
    from swarm_pso_node.cdr import parse_twist_stamped
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 5
    msg.twist.linear.x, msg.twist.angular.z = -0.25, 1.75
    stamp, linear, angular = parse_twist_stamped(bytes(serialize_message(msg)))
    assert stamp_seconds(stamp) == pytest.approx(3.000000005)
    assert (linear, angular) == (-0.25, 1.75)


@pytest.mark.parametrize('robot, frame', [('robot_3', ''), ('robot_12', 'some/frame')])
def test_parse_pbest_header_matches_deserialize(robot, frame):
    from swarm_msgs.msg import Candidate, PersonalBests

    from swarm_pso_node.cdr import parse_pbest_header
    msg = PersonalBests(robot=robot, robot_index=int(robot.split('_')[1]), epoch=2,
                        iteration=41, round=3, final=True)
    msg.header.frame_id = frame
    msg.candidates = [Candidate(particle=1, born=0, position=[0.5] * 24, count=2)]
    data = bytes(serialize_message(msg))
    assert parse_pbest_header(data) == (robot, msg.robot_index, 2, 41, 3, True)
    with pytest.raises((ValueError, struct.error)):
        parse_pbest_header(data[:14])
