"""Per-robot authentication (swarm_pso_node/auth.py): keys file, /swarm/pbest tags and
sequence numbers, wheel-command tags. ROS-free: messages here are plain byte strings."""
from __future__ import annotations

import os
import stat
import struct

import pytest

from swarm_pso_node import auth


def _msg(body: bytes, tag_at: int = 8) -> bytes:
    """A stand-in serialised message: 8 bytes, 32 tag bytes at tag_at, then the body."""
    return b'H' * tag_at + auth.NO_TAG + body


def _signed(signer: auth.Signer, body: bytes, tag_at: int = 8) -> bytes:
    data = bytearray(_msg(body, tag_at))
    data[tag_at:tag_at + auth.TAG_BYTES] = signer.tag(bytes(data), tag_at)
    return bytes(data)


def test_keys_file_round_trip_with_mode_0600(tmp_path):
    keys = auth.generate_keys(5)
    assert len(set(keys.values())) == 5 and all(len(k) == auth.KEY_BYTES for k in keys.values())
    path = auth.write_keys_file(tmp_path / 'keys.txt', keys)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert auth.load_keys_file(path, robots=5) == keys
    assert not [p for p in tmp_path.iterdir() if p.name != 'keys.txt']     # no temp left


def test_keys_file_errors_are_one_line(tmp_path):
    path = auth.write_keys_file(tmp_path / 'keys.txt', auth.generate_keys(2))
    with pytest.raises(auth.KeysError, match='no key for robot_2'):
        auth.load_keys_file(path, robots=3)
    os.chmod(path, 0o644)
    with pytest.raises(auth.KeysError, match='readable by others'):
        auth.load_keys_file(path)
    bad = tmp_path / 'bad.txt'
    bad.write_text('robot_0 abcd\n')
    os.chmod(bad, 0o600)
    with pytest.raises(auth.KeysError, match='line 1'):
        auth.load_keys_file(bad)
    with pytest.raises(auth.KeysError, match='missing.txt'):
        auth.load_keys_file(tmp_path / 'missing.txt')


def test_authentic_messages_pass_and_every_forgery_is_dropped_and_counted():
    keys = auth.generate_keys(3)
    v = auth.Verifier(keys)
    s1 = auth.Signer(keys['robot_1'])
    good = _signed(s1, b'payload-1')
    seq = s1.next_seq()
    assert v.check('robot_1', seq, good, 8) is None
    assert v.check('robot_1', seq, good, 8) == 'replayed'              # the same again
    assert v.check('robot_1', seq - 5, good, 8) == 'replayed'          # an older one
    assert v.check('robot_1', s1.next_seq(), _msg(b'payload-1'), 8) == 'unauthenticated'
    tampered = good[:-1] + b'2'
    assert v.check('robot_1', s1.next_seq(), tampered, 8) == 'bad tag'
    # Signed with robot_2's key but claiming robot_1: wrongly keyed.
    s2 = auth.Signer(keys['robot_2'])
    assert v.check('robot_1', s1.next_seq(), _signed(s2, b'x'), 8) == 'bad tag'
    assert v.check('robot_7', 1, _signed(s2, b'x'), 8) == 'unauthenticated'   # no key
    assert v.check('robot_1', s1.next_seq(), good, -1) == 'unauthenticated'   # no layout
    assert v.counts() == {'pbest_unauthenticated': 3, 'pbest_bad_tag': 2, 'pbest_replayed': 2}
    # A real newer message still passes after all of that.
    assert v.check('robot_1', s1.next_seq(), _signed(s1, b'payload-2'), 8) is None


def test_the_tag_covers_the_bytes_on_both_sides_of_it():
    key = auth.generate_keys(1)['robot_0']
    s = auth.Signer(key)
    data = _signed(s, b'tail', tag_at=12)
    v = auth.Verifier({'robot_0': key})
    head_changed = b'X' + data[1:]
    assert v.check('robot_0', 1, head_changed, 12) == 'bad tag'
    assert v.check('robot_0', 2, data, 12) is None


def test_sequence_numbers_grow_across_signers_of_one_robot():
    key = auth.generate_keys(1)['robot_0']
    first = auth.Signer(key)
    seqs = [first.next_seq() for _ in range(100)]
    assert seqs == sorted(set(seqs))
    restarted = auth.Signer(key)        # a restarted learner: never taken for a replay
    assert restarted.next_seq() > seqs[-1]


def test_command_tags_bind_key_stamp_and_twist():
    keys = auth.generate_keys(2)
    stamp = struct.pack('<iI', 12, 128_000_000)
    tag = auth.command_tag(keys['robot_0'], stamp, 0.1, -0.5)
    frame = f'robot_0/base_link{auth.CMD_TAG_SEP}{tag}'
    assert auth.command_ok(keys['robot_0'], frame, stamp, 0.1, -0.5)
    assert auth.command_ok(keys['robot_0'], frame.encode(), stamp, 0.1, -0.5)
    assert not auth.command_ok(keys['robot_1'], frame, stamp, 0.1, -0.5)     # other key
    assert not auth.command_ok(keys['robot_0'], frame, stamp, 0.1, 1e308)    # other twist
    other = struct.pack('<iI', 12, 256_000_000)
    assert not auth.command_ok(keys['robot_0'], frame, other, 0.1, -0.5)     # other step
    assert not auth.command_ok(keys['robot_0'], 'robot_0/base_link', stamp, 0.1, -0.5)
    assert not auth.command_ok(keys['robot_0'], frame[:-1], stamp, 0.1, -0.5)
