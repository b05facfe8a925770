"""The hot-path CDR codecs agree with rclpy's own (de)serialiser."""
import array
import struct

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from swarm_msgs.msg import Proximity

from swarm_pso_node.ros.cdr import TwistStampedTemplate, parse_proximity, stamp_seconds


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
    from swarm_pso_node.ros.cdr import parse_twist_stamped
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 5
    msg.twist.linear.x, msg.twist.angular.z = -0.25, 1.75
    stamp, linear, angular, got_frame = parse_twist_stamped(bytes(serialize_message(msg)))
    assert stamp_seconds(stamp) == pytest.approx(3.000000005)
    assert (linear, angular, got_frame) == (-0.25, 1.75, frame.encode())


def test_signed_twist_template_carries_a_tag_the_bridge_accepts():
    from swarm_pso_node import auth
    from swarm_pso_node.ros.cdr import parse_twist_stamped
    keys = auth.generate_keys(2)
    tpl = TwistStampedTemplate('robot_1/base_link', keys['robot_1'])
    stamp = struct.pack('<iI', 9, 256_000_000)
    data = tpl.set(stamp, 0.0625, -3.0)
    msg = deserialize_message(data, TwistStamped)
    assert msg.header.frame_id.startswith('robot_1/base_link#')
    assert (msg.twist.linear.x, msg.twist.angular.z) == (0.0625, -3.0)
    got_stamp, lin, ang, frame = parse_twist_stamped(data)
    assert got_stamp == stamp and auth.command_ok(keys['robot_1'], frame, stamp, lin, ang)
    assert not auth.command_ok(keys['robot_0'], frame, stamp, lin, ang)
    # The tag follows every patch of the template (next step, other speeds).
    data2 = tpl.set(struct.pack('<iI', 9, 384_000_000), 0.5, 0.5)
    s2, l2, a2, f2 = parse_twist_stamped(data2)
    assert f2 != frame and auth.command_ok(keys['robot_1'], f2, s2, l2, a2)


@pytest.mark.parametrize('robot, frame', [('robot_3', ''), ('robot_12', 'some/frame')])
def test_parse_pbest_header_matches_deserialize(robot, frame):
    from swarm_msgs.msg import Candidate, PersonalBests

    from swarm_pso_node.ros.cdr import parse_pbest_header
    msg = PersonalBests(robot=robot, robot_index=int(robot.split('_')[1]), epoch=2,
                        iteration=41, round=3, final=True)
    msg.header.frame_id = frame
    msg.candidates = [Candidate(particle=1, born=0, position=[0.5] * 24, count=2)]
    data = bytes(serialize_message(msg))
    head = parse_pbest_header(data)
    assert head[:7] == (robot, msg.robot_index, 2, 41, 3, True, 0)
    tag_at = head[7]
    assert data[tag_at:tag_at + 32] == bytes(32)
    with pytest.raises((ValueError, struct.error)):
        parse_pbest_header(data[:14])


def test_signed_pbest_has_seq_and_tag_where_rclpy_puts_them():
    """sign_pbest patches the seq and auth fields in place; rclpy reads them back, and the
    tag verifies over exactly the other bytes."""
    from swarm_msgs.msg import Candidate, PersonalBests

    from swarm_pso_node import auth
    from swarm_pso_node.ros.cdr import parse_pbest_header, sign_pbest
    keys = auth.generate_keys(3)
    signer = auth.Signer(keys['robot_2'])
    for robot_name in ('robot_2', 'robot_123'):      # two alignments of the seq field
        msg = PersonalBests(robot=robot_name, robot_index=2, epoch=1, iteration=5, round=0)
        msg.candidates = [Candidate(particle=4, born=3, position=[0.25] * 24, count=2,
                                    mean=0.5, m2=0.01, is_pbest=True)]
        signed = sign_pbest(bytes(serialize_message(msg)), signer)
        back = deserialize_message(signed, PersonalBests)
        assert back.seq == signer.last_seq and bytes(back.auth) != bytes(32)
        assert list(back.candidates[0].position) == [0.25] * 24 and back.iteration == 5
        *_, seq, tag_at = parse_pbest_header(signed)
        assert seq == back.seq and bytes(back.auth) == signed[tag_at:tag_at + 32]
        v = auth.Verifier(keys)
        assert v.check('robot_2', seq, signed, tag_at) is None
        # The same content serialised by rclpy with these fields verifies too.
        again = bytes(serialize_message(back))
        assert auth.Verifier(keys).check('robot_2', seq, again, tag_at) is None
        changed = bytearray(signed)
        changed[-8] ^= 1                                  # a bit of the last candidate's m2
        assert auth.Verifier(keys).check('robot_2', seq, bytes(changed), tag_at) == 'bad tag'
