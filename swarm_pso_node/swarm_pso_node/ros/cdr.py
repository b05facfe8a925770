"""Hand-rolled CDR codecs for the messages of the lockstep hot path (learner and bridge).

Deserialising a Proximity into a Python message object and serialising a TwistStamped
cost tens of microseconds each, per robot and step (docs/architecture.md section 10); reading the few
fields we need straight from the bytes, and patching a pre-serialised command, is much
cheaper. Only little-endian CDR (what Fast DDS writes on x86/ARM) takes the fast path;
anything else goes through rclpy's generic (de)serialiser.
"""
from __future__ import annotations

import struct

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from swarm_msgs.msg import Proximity

from .. import auth

CDR_LE = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_STAMP = struct.Struct('<iI')
_TWIST_HEAD = struct.Struct('<iII')     # stamp sec, nanosec, frame_id length
_SIX_D = struct.Struct('<6d')


def _string_end(data: bytes, off: int) -> int:
    """Offset just past a CDR string starting (4-aligned) at ``off``."""
    (n,) = _U32.unpack_from(data, off)
    end = off + 4 + n
    if n == 0 or end > len(data):
        raise ValueError('truncated string')
    return end


def _align(off: int, n: int) -> int:
    return off + ((-(off - 4)) % n)      # alignment counts from the end of the 4-byte header


def _doubles(data: bytes, off: int) -> tuple[np.ndarray, int]:
    off = _align(off, 4)
    (n,) = _U32.unpack_from(data, off)
    off += 4
    if n:
        off = _align(off, 8)
    end = off + 8 * n
    if end > len(data):
        raise ValueError('truncated float64 sequence')
    return np.frombuffer(data, dtype='<f8', count=n, offset=off), end


def parse_proximity(data: bytes) -> tuple[bytes, int, np.ndarray, np.ndarray]:
    """(stamp as 8 bytes sec+nanosec, step, values (S,), true_values (S',)) of a Proximity.

    Raises ValueError (or struct.error) for a truncated or malformed buffer.
    """
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, Proximity)
        st = msg.header.stamp
        return (_STAMP.pack(st.sec, st.nanosec), int(msg.step),
                np.asarray(msg.values, dtype=float), np.asarray(msg.true_values, dtype=float))
    off = _string_end(data, 12)                    # header.frame_id
    off = _string_end(data, _align(off, 4))        # robot
    off = _align(off, 8)
    (step,) = _U64.unpack_from(data, off)
    values, off = _doubles(data, off + 8)
    true, _ = _doubles(data, off)
    return bytes(data[4:12]), step, values, true


def stamp_seconds(stamp: bytes) -> float:
    sec, nsec = _STAMP.unpack(stamp)
    return sec + nsec * 1e-9


def parse_twist_stamped(data: bytes) -> tuple[bytes, float, float, bytes]:
    """(stamp as 8 LE bytes, linear.x, angular.z, header.frame_id as bytes) of a
    serialised TwistStamped (the frame carries the command's tag, see auth.py).

    Raises ValueError for a truncated or malformed buffer. Big-endian senders (rare) go
    through the generic deserialiser.
    """
    if data[:4] != CDR_LE:
        msg = deserialize_message(data, TwistStamped)
        st = msg.header.stamp
        return (_STAMP.pack(st.sec, st.nanosec), msg.twist.linear.x, msg.twist.angular.z,
                msg.header.frame_id.encode())
    _, _, strlen = _TWIST_HEAD.unpack_from(data, 4)
    off = 16 + strlen
    off = _align(off, 8)                        # doubles are 8-aligned from the CDR body
    if off + 48 > len(data) or strlen == 0:
        raise ValueError('truncated TwistStamped')
    v = _SIX_D.unpack_from(data, off)
    return data[4:12], v[0], v[5], data[16:15 + strlen]


class TwistStampedTemplate:
    """A serialised TwistStamped whose stamp, linear.x and angular.z are patched in place.

    With a ``key`` the frame is ``<frame_id>#<tag>`` and ``set`` writes the command's tag
    (auth.command_tag) into it: the bridge accepts only commands of this robot's key.
    """

    def __init__(self, frame_id: str, key: bytes | None = None) -> None:
        msg = TwistStamped()
        self._key = key
        if key is not None:
            frame_id = f'{frame_id}{auth.CMD_TAG_SEP}' + '0' * (2 * auth.CMD_TAG_BYTES)
        msg.header.frame_id = frame_id
        msg.twist.linear.x = 1.2345e300
        msg.twist.angular.z = -1.2345e300
        data = bytes(serialize_message(msg))
        if data[:4] != CDR_LE:
            raise RuntimeError('serialised TwistStamped is not little-endian CDR')
        self._lin = data.index(struct.pack('<d', 1.2345e300))
        self._ang = data.index(struct.pack('<d', -1.2345e300))
        self._tag = 16 + len(frame_id) - 2 * auth.CMD_TAG_BYTES
        self.buf = bytearray(data)
        self.set(b'\x00' * 8, 0.0, 0.0)

    def set(self, stamp: bytes, linear: float, angular: float) -> bytes:
        buf = self.buf
        buf[4:12] = stamp
        struct.pack_into('<d', buf, self._lin, linear)
        struct.pack_into('<d', buf, self._ang, angular)
        if self._key is not None:
            tag = auth.command_tag(self._key, stamp, linear, angular).encode()
            buf[self._tag:self._tag + len(tag)] = tag
        return bytes(buf)


_PBEST_KEY = struct.Struct('<IIIIB')     # robot_index, epoch, iteration, round, final


def parse_pbest_header(data: bytes) -> tuple[str, int, int, int, int, bool, int, int]:
    """(robot, robot_index, epoch, iteration, round, final, seq, tag_at) of a serialised
    PersonalBests; ``tag_at`` is the offset of the 32 ``auth`` bytes (-1: a big-endian
    message, which cannot be checked and so is never authentic).

    Reads only the fixed fields before the candidates (a few microseconds), so a flood of
    messages can be sorted and authenticated per sender before any of them is fully
    deserialised. Raises ValueError (or struct.error) for a truncated or malformed buffer.
    """
    if data[:4] != CDR_LE:
        from swarm_msgs.msg import PersonalBests
        m = deserialize_message(data, PersonalBests)
        return m.robot, m.robot_index, m.epoch, m.iteration, m.round, m.final, m.seq, -1
    off = _string_end(data, 12)                    # header.frame_id
    start = _align(off, 4)
    off = _string_end(data, start)                 # robot
    robot = bytes(data[start + 4:off - 1]).decode('utf-8', 'replace')
    seq_at = _align(off, 8)
    (seq,) = _U64.unpack_from(data, seq_at)
    tag_at = seq_at + 8
    idx, epoch, iteration, rnd, final = _PBEST_KEY.unpack_from(data, tag_at + auth.TAG_BYTES)
    return robot, idx, epoch, iteration, rnd, bool(final), seq, tag_at


def sign_pbest(data: bytes, signer: auth.Signer) -> bytes:
    """``data`` (a serialised PersonalBests, little-endian) with the next ``seq`` of
    ``signer`` and its tag filled in."""
    *_, tag_at = parse_pbest_header(data)
    if tag_at < 0:
        raise ValueError('only little-endian CDR can be signed')
    buf = bytearray(data)
    _U64.pack_into(buf, tag_at - 8, signer.next_seq())
    buf[tag_at:tag_at + auth.TAG_BYTES] = signer.tag(bytes(buf), tag_at)
    return bytes(buf)
