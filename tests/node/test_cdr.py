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
    from swarm_pso_node import auth, keyring, links
    from swarm_pso_node.ros.cdr import parse_twist_stamped
    from swarm_pso_node import keyring
    keys = {r: ring.links[r] for r, ring in keyring.generate(2).items() if r.startswith('robot')}
    session, other = keyring.new_session(), keyring.new_session()
    tpl = TwistStampedTemplate('robot_1/base_link', keys['robot_1'])
    stamp = struct.pack('<iI', 9, 256_000_000)
    data = tpl.set(stamp, 0.0625, -3.0, session)
    msg = deserialize_message(data, TwistStamped)
    assert msg.header.frame_id.startswith('robot_1/base_link#')
    assert (msg.twist.linear.x, msg.twist.angular.z) == (0.0625, -3.0)
    got_stamp, lin, ang, frame = parse_twist_stamped(data)
    assert got_stamp == stamp
    assert links.command_ok(keys['robot_1'], session, frame, stamp, lin, ang)
    assert not links.command_ok(keys['robot_0'], session, frame, stamp, lin, ang)
    assert not links.command_ok(keys['robot_1'], other, frame, stamp, lin, ang)
    # The tag follows every patch of the template (next step, other speeds).
    data2 = tpl.set(struct.pack('<iI', 9, 384_000_000), 0.5, 0.5, session)
    s2, l2, a2, f2 = parse_twist_stamped(data2)
    assert f2 != frame and links.command_ok(keys['robot_1'], session, f2, s2, l2, a2)


def test_proximity_template_carries_session_and_a_reading_mac():
    from swarm_pso_node import keyring, links
    from swarm_pso_node.ros import cdr
    session = keyring.new_session()
    keys = [b'\x05' * 32, b'\x06' * 32]
    names = ['robot_0', 'robot_1']
    tpl = cdr.ProximityTemplate(names, [f'{n}/base_link' for n in names], 3, session, keys)
    values, true = np.full((2, 3), 0.25), np.full((2, 3), 0.5)
    stamp = struct.pack('<iI', 2, 0)
    tpl.fill(stamp, 20, values, true)
    for k, name in enumerate(names):
        got_stamp, step, v, t, got_session, tag = cdr.parse_proximity_auth(tpl.message(k))
        assert (got_stamp, step, got_session) == (stamp, 20, session)
        assert tag == links.reading_auth(keys[k], session, name, stamp, 20, v, t)
        assert tag != links.reading_auth(keys[1 - k], session, name, stamp, 20, v, t)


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
    assert data[tag_at:tag_at + 64] == bytes(64)
    with pytest.raises((ValueError, struct.error)):
        parse_pbest_header(data[:14])


def test_signed_pbest_has_seq_and_tag_where_rclpy_puts_them():
    """sign_pbest patches the seq and auth fields in place; rclpy reads them back, and the
    tag verifies over exactly the other bytes."""
    from swarm_msgs.msg import Candidate, PersonalBests

    from swarm_pso_node import auth, keyring
    from swarm_pso_node.ros.cdr import parse_pbest_header, sign_pbest
    rings = keyring.generate(3)
    signer = auth.Signer(rings['robot_2'].signing_key())

    def verifier() -> auth.Verifier:           # what robot_0 holds: public keys
        return auth.Verifier({'robot_2': rings['robot_0'].public_key('robot_2')},
                             auth.max_ahead_ns(30))
    for robot_name in ('robot_2', 'robot_123'):      # two alignments of the seq field
        msg = PersonalBests(robot=robot_name, robot_index=2, epoch=1, iteration=5, round=0)
        msg.candidates = [Candidate(particle=4, born=3, position=[0.25] * 24, count=2,
                                    mean=0.5, m2=0.01, is_pbest=True)]
        signed = sign_pbest(bytes(serialize_message(msg)), signer)
        back = deserialize_message(signed, PersonalBests)
        assert back.seq == signer.last_seq and bytes(back.auth) != bytes(64)
        assert list(back.candidates[0].position) == [0.25] * 24 and back.iteration == 5
        *_, seq, tag_at = parse_pbest_header(signed)
        assert seq == back.seq and bytes(back.auth) == signed[tag_at:tag_at + 64]
        v = verifier()
        assert v.check('robot_2', seq, signed, tag_at) is None
        # Serialised again by rclpy, the header parses to the same seq and tag place. (Its
        # bytes need not verify: rclpy's serialiser leaves alignment padding as it finds
        # it in memory, seen as 2 differing bytes in about 1 of 25 re-serialisations.)
        again = bytes(serialize_message(back))
        assert parse_pbest_header(again)[6:] == (seq, tag_at)
        assert again[tag_at:tag_at + 64] == signed[tag_at:tag_at + 64]
        changed = bytearray(signed)
        changed[-8] ^= 1                                  # a bit of the last candidate's m2
        assert verifier().check('robot_2', seq, bytes(changed), tag_at) == 'bad tag'


def test_signed_status_has_seq_and_signature_last():
    """sign_status fills the LAST fields of LearnerStatus (seq, auth[64]) where rclpy
    reads them; verified_status gives the message back only if robot k signed it for k."""
    from swarm_msgs.msg import LearnerStatus

    from swarm_pso_node import auth, keyring
    from swarm_pso_node.ros.cdr import parse_status_tail, sign_status, verified_status
    rings = keyring.generate(3)
    signer = auth.Signer(rings['robot_1'].signing_key(), auth.STATUS)
    for robot, phase in (('robot_1', 'done'), ('robot_1', 'evaluating'), ('robot_0', 'done')):
        msg = LearnerStatus(robot=robot, phase=phase, epoch=2, neighbours=['robot_0'],
                            best_fitness=float('nan'), flood_senders=['x'] * (len(phase) % 3))
        signed = sign_status(bytes(serialize_message(msg)), signer)
        back = deserialize_message(signed, LearnerStatus)
        seq, tag_at = parse_status_tail(signed)
        assert back.seq == seq == signer.last_seq and bytes(back.auth) == signed[tag_at:]
        assert back.phase == phase and len(signed) - tag_at == 64
        v = auth.status_verifier(rings['bridge'], ['robot_0', 'robot_1'], auth.max_ahead_ns(30))
        got = verified_status(v, 'robot_1', signed)
        assert (got is not None) == (robot == 'robot_1'), robot   # robot_0's name: refused
        assert verified_status(v, 'robot_0', signed) is None       # robot_1 cannot sign as 0
        assert verified_status(v, 'robot_1', bytes(serialize_message(msg))) is None  # unsigned
        assert verified_status(v, 'robot_1', b'\x00\x01') is None                  # garbage
        c = v.counts()
        assert c['status_bad_tag'] >= 1 and c['status_unauthenticated'] == 2, c


# ------------------------------------------------------------- encoders of the bridge
def test_bridge_templates_match_rclpy():
    from swarm_msgs.msg import TrackedPoses

    from swarm_pso_node.ros import cdr
    names = ['robot_0', 'robot_10', 'r']
    raw = cdr.ProximityTemplate(names, [f'{n}/base_link' for n in names], 9)
    rng = np.random.default_rng(0)
    values, true = rng.random((3, 9)), rng.random((3, 9))
    stamp = cdr.stamp_bytes(12, 345_000_000)
    raw.fill(stamp, 97, values, true)
    for k, name in enumerate(names):
        msg = deserialize_message(raw.message(k), Proximity)
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345_000_000)
        assert msg.header.frame_id == f'{name}/base_link' and msg.robot == name
        assert msg.step == 97
        np.testing.assert_array_equal(msg.values, values[k])
        np.testing.assert_array_equal(msg.true_values, true[k])
        np.testing.assert_array_equal(parse_proximity(raw.message(k))[2], values[k])
    poses = rng.random((3, 3))
    msg = deserialize_message(cdr.TrackedPosesTemplate(names, 'arena').fill(stamp, poses),
                              TrackedPoses)
    assert [p.name for p in msg.poses] == names and msg.header.frame_id == 'arena'
    np.testing.assert_array_equal([[p.x, p.y, p.theta] for p in msg.poses], poses)
    from rosgraph_msgs.msg import Clock
    clock = deserialize_message(cdr.encode_clock(stamp), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (12, 345_000_000)


def test_stamps_have_one_layout():
    from builtin_interfaces.msg import Time

    from swarm_pso_node.ros import cdr
    t = Time(sec=5, nanosec=7)
    assert cdr.stamp_of(t) == cdr.stamp_bytes(5, 7) == cdr.stamp_from_ns(5_000_000_007)
    msg = TwistStamped()
    msg.header.stamp = t
    assert bytes(serialize_message(msg))[4:12] == cdr.stamp_of(t)


# ---------------------------------------------------------------------- bounds checks
def _samples() -> dict:
    from swarm_msgs.msg import Candidate, PersonalBests

    from swarm_pso_node.ros import cdr
    prox = Proximity(robot='robot_1', step=5)
    prox.header.frame_id = 'robot_1/base_link'
    prox.values = array.array('d', [0.5] * 9)
    prox.true_values = array.array('d', [0.25] * 9)
    twist = TwistStamped()
    twist.header.frame_id = 'robot_1/base_link#' + 'ab' * 16
    pb = PersonalBests(robot='robot_1', robot_index=1)
    pb.candidates = [Candidate(position=[0.5] * 24)]
    return {cdr.parse_proximity: bytes(serialize_message(prox)),
            cdr.parse_twist_stamped: bytes(serialize_message(twist)),
            cdr.parse_pbest_header: bytes(serialize_message(pb))}


def test_every_truncation_is_a_clear_rejection():
    """Each prefix of a valid message is rejected with CdrError (or, where the prefix still
    holds every field the codec reads, parsed) -- never another exception."""
    from swarm_pso_node.ros.cdr import CdrError
    for parse, data in _samples().items():
        parse(data)
        for n in range(len(data)):
            try:
                parse(data[:n])
            except CdrError:
                pass


def test_lying_lengths_are_rejected_without_allocating():
    from swarm_pso_node.ros.cdr import CdrError
    samples = _samples()
    for parse, data in samples.items():
        # Every 4-byte word in turn claims a huge length (string or sequence count).
        for at in range(4, len(data) - 4, 4):
            bad = bytearray(data)
            bad[at:at + 4] = struct.pack('<I', 0xFFFFFFF0)
            try:
                out = parse(bytes(bad))
            except CdrError:
                continue
            # Parsed: the word was not a length; the result is bounded by the buffer.
            for part in out:
                if isinstance(part, np.ndarray):
                    assert part.nbytes <= len(bad)
    # An unterminated string is not taken for one.
    from swarm_pso_node.ros.cdr import parse_proximity
    bad = bytearray(samples[parse_proximity])
    bad[12 + 4 + 17] = ord('x')                 # the frame_id's NUL
    with pytest.raises(CdrError):
        parse_proximity(bytes(bad))


# ------------------------------------------------------------ start-up check, fallback
def test_a_codec_that_disagrees_with_rclpy_falls_back_with_one_warning(monkeypatch):
    """verify() catches a broken codec (here: a parser that reads the wrong step) and
    switches it to rclpy's generic path, which still gives the right answer."""
    from swarm_pso_node.ros import cdr
    real = cdr._U64
    monkeypatch.setattr(cdr, 'FAST', dict(cdr.FAST))
    monkeypatch.setattr(cdr, 'MISMATCHES', dict(cdr.MISMATCHES))

    class _Short(struct.Struct):                    # a codec bug: reads 32 of the 64 bits
        def unpack_from(self, buf, offset=0):
            (v,) = real.unpack_from(buf, offset)
            return (v & 0xFFFF_FFFF,)
    monkeypatch.setattr(cdr, '_U64', _Short('<Q'))
    bad = cdr.verify(['proximity', 'twist_stamped'])
    assert set(bad) == {'proximity'} and not cdr.FAST['proximity'] and cdr.FAST['twist_stamped']
    warnings = []
    assert not cdr.check(warnings.append, ('proximity', 'twist_stamped'))
    assert len(warnings) == 1 and 'proximity' in warnings[0] and 'generic' in warnings[0]
    msg = Proximity(robot='robot_0', step=2**60 + 1)
    msg.values = array.array('d', [0.5, 0.25])
    stamp, step, values, true = cdr.parse_proximity(bytes(serialize_message(msg)))
    assert step == 2**60 + 1 and values.tolist() == [0.5, 0.25] and true.size == 0
    # Templates built now serialise through rclpy.
    tpl = cdr.ProximityTemplate(['robot_0'], ['robot_0/base_link'], 2)
    assert not tpl.fast
    tpl.fill(cdr.stamp_bytes(1, 2), 2**60 + 1, np.array([[0.5, 0.25]]), np.array([[0.0, 1.0]]))
    back = deserialize_message(tpl.message(0), Proximity)
    assert back.step == 2**60 + 1 and list(back.true_values) == [0.0, 1.0]
    with pytest.raises(cdr.CdrError):
        cdr.parse_proximity(b'\x00\x01\x00\x00' + b'\xff' * 3)   # generic path: rejected too


def test_generic_fallback_of_every_encoder_matches_the_fast_one(monkeypatch):
    from swarm_pso_node import auth
    from swarm_pso_node.ros import cdr
    key = bytes(range(auth.KEY_BYTES))
    stamp = cdr.stamp_bytes(3, 256_000_000)
    poses = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    fast = (cdr.TwistStampedTemplate('robot_0/base_link', key).set(stamp, 0.5, -1.0),
            cdr.TrackedPosesTemplate(['a', 'bb'], 'arena').fill(stamp, poses),
            cdr.encode_clock(stamp))
    monkeypatch.setattr(cdr, 'FAST', {name: False for name in cdr.FAST})
    slow = (cdr.TwistStampedTemplate('robot_0/base_link', key).set(stamp, 0.5, -1.0),
            cdr.TrackedPosesTemplate(['a', 'bb'], 'arena').fill(stamp, poses),
            cdr.encode_clock(stamp))
    from rosgraph_msgs.msg import Clock
    from swarm_msgs.msg import TrackedPoses
    for f, s, t in zip(fast, slow, (TwistStamped, TrackedPoses, Clock)):
        assert deserialize_message(f, t) == deserialize_message(s, t)
    assert cdr.parse_twist_stamped(slow[0])[3].startswith(b'robot_0/base_link#')


# --------------------------------------------------------- codecs tied to the .msg files
def _msg_fields(type_name: str) -> list[tuple[str, str]]:
    """(type, name) of each field of an interface's .msg file, in order (no constants)."""
    from swarm_bringup.ros2cli.bag import msg_file
    out = []
    for line in msg_file(type_name).read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if not line or '=' in line.split()[-1] or '=' in line:
            continue
        typ, name = line.split()[:2]
        out.append((typ, name))
    return out


def test_every_codec_walks_the_fields_of_its_msg_file_in_order():
    """A change to a .msg file (ours or a standard one a codec relies on) fails here: the
    codec's declared layout must be the file's fields, in order (a prefix for codecs that
    read only the head of a message), down to every nested type."""
    from swarm_pso_node.ros import cdr
    for type_name, layout in cdr.LAYOUTS.items():
        fields = _msg_fields(type_name)
        if type_name in cdr.PREFIX_ONLY:
            fields = fields[:len(layout)]
        assert tuple(fields) == layout, type_name
    # Every nested message type a layout names has a layout of its own.
    for type_name, layout in cdr.LAYOUTS.items():
        pkg = type_name.split('/')[0]
        for typ, _name in layout:
            base = typ.split('[')[0]
            if base[0].isupper() or '/' in base:
                full = base.replace('/', '/msg/') if '/' in base else f'{pkg}/msg/{base}'
                assert full in cdr.LAYOUTS, (type_name, typ)
    for codec, types in cdr.CODECS.items():
        assert all(t in cdr.LAYOUTS for t in types), codec


def test_layouts_agree_with_the_generated_message_classes():
    """The rosidl-generated classes (what rclpy serialises) have the same field order."""
    import importlib

    from swarm_pso_node.ros import cdr
    for type_name, layout in cdr.LAYOUTS.items():
        pkg, _, name = type_name.split('/')
        cls = getattr(importlib.import_module(f'{pkg}.msg'), name)
        names = list(cls.get_fields_and_field_types())
        if type_name in cdr.PREFIX_ONLY:
            names = names[:len(layout)]
        assert names == [n for _, n in layout], type_name
