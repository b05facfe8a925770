"""Every hand-written CDR codec of the project: the hot path's parsers and encoders.

Deserialising a Proximity into a Python message object and serialising a TwistStamped
cost tens of microseconds each, per robot and step (docs/architecture.md section 10);
reading the few fields we need straight from the bytes, and patching pre-serialised
messages, is much cheaper. Only little-endian CDR (what Fast DDS writes on x86/ARM) takes
the fast path; anything else goes through rclpy's generic (de)serialiser.

Rules that keep this safe:

* ``LAYOUTS`` lists, per message type, the fields a codec walks, in order; a test ties
  them to the ``.msg`` files, so a changed interface fails it.
* ``verify()`` runs every codec once against rclpy's own serialisation of sample
  messages (at import; nodes call ``check()`` to log the outcome). A codec that
  disagrees is switched to the generic (message-object) path, and ``check()`` says so
  in one warning.
* Every parse is bounds-checked: a truncated or lying buffer raises ``CdrError`` (a
  ``ValueError``; callers count it as a rejection), never ``IndexError``/``struct.error``,
  and a claimed length is checked against the buffer before anything is read.

Stamps travel as the 8 CDR bytes of ``builtin_interfaces/Time`` (sec int32, nanosec
uint32, little-endian), so an echoed stamp compares bit for bit; ``stamp_bytes``,
``stamp_from_ns`` and ``stamp_of`` are the one way to make them.
"""
from __future__ import annotations

import array
import struct
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from swarm_msgs.msg import LearnerStatus, PersonalBests, Proximity, RobotPose2D, TrackedPoses

from .. import auth, links

CDR_LE = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_F64 = struct.Struct('<d')
_STAMP = struct.Struct('<iI')
_TWIST_HEAD = struct.Struct('<iII')     # stamp sec, nanosec, frame_id length
_SIX_D = struct.Struct('<6d')
_PBEST_KEY = struct.Struct('<IIIIB')    # robot_index, epoch, iteration, round, final

# The fields each codec walks, in order ('.msg' type names; a package-local type without
# its package). PREFIX_ONLY: the codec reads these leading fields and ignores the rest.
LAYOUTS: dict[str, tuple[tuple[str, str], ...]] = {
    'builtin_interfaces/msg/Time': (('int32', 'sec'), ('uint32', 'nanosec')),
    'std_msgs/msg/Header': (('builtin_interfaces/Time', 'stamp'), ('string', 'frame_id')),
    'rosgraph_msgs/msg/Clock': (('builtin_interfaces/Time', 'clock'),),
    'geometry_msgs/msg/Vector3': (('float64', 'x'), ('float64', 'y'), ('float64', 'z')),
    'geometry_msgs/msg/Twist': (('Vector3', 'linear'), ('Vector3', 'angular')),
    'geometry_msgs/msg/TwistStamped': (('std_msgs/Header', 'header'), ('Twist', 'twist')),
    'swarm_msgs/msg/Proximity': (('std_msgs/Header', 'header'), ('string', 'robot'),
                                 ('uint64', 'step'), ('float64[]', 'values'),
                                 ('float64[]', 'true_values'), ('uint8[16]', 'session'),
                                 ('uint8[32]', 'auth')),
    'swarm_msgs/msg/RobotPose2D': (('string', 'name'), ('float64', 'x'), ('float64', 'y'),
                                   ('float64', 'theta')),
    'swarm_msgs/msg/TrackedPoses': (('std_msgs/Header', 'header'), ('RobotPose2D[]', 'poses'),
                                    ('uint8[16]', 'session'), ('uint8[]', 'tags')),
    'swarm_msgs/msg/PersonalBests': (('std_msgs/Header', 'header'), ('string', 'robot'),
                                     ('uint64', 'seq'), ('uint8[64]', 'auth'),
                                     ('uint32', 'robot_index'), ('uint32', 'epoch'),
                                     ('uint32', 'iteration'), ('uint32', 'round'),
                                     ('bool', 'final')),
}
PREFIX_ONLY = frozenset({'swarm_msgs/msg/PersonalBests'})
# Codec -> the message types whose layout it relies on.
CODECS: dict[str, tuple[str, ...]] = {
    'proximity': ('swarm_msgs/msg/Proximity',),
    'twist_stamped': ('geometry_msgs/msg/TwistStamped',),
    'tracked_poses': ('swarm_msgs/msg/TrackedPoses',),
    'clock': ('rosgraph_msgs/msg/Clock',),
    'pbest_header': ('swarm_msgs/msg/PersonalBests',),
}
# Codec -> True while it agrees with rclpy (set by verify()).
FAST: dict[str, bool] = {name: True for name in CODECS}
MISMATCHES: dict[str, str] = {}


class CdrError(ValueError):
    """A buffer that is not a well-formed message of the expected type."""


# ------------------------------------------------------------------------------ stamps
def stamp_bytes(sec: int, nanosec: int) -> bytes:
    """The 8 CDR bytes of a builtin_interfaces/Time."""
    return _STAMP.pack(sec, nanosec)


def stamp_from_ns(ns: int) -> bytes:
    return _STAMP.pack(*divmod(int(ns), 1_000_000_000))


def stamp_of(time_msg: Any) -> bytes:
    """The CDR bytes of a builtin_interfaces/Time message object (e.g. header.stamp)."""
    return _STAMP.pack(time_msg.sec, time_msg.nanosec)


def stamp_seconds(stamp: bytes) -> float:
    sec, nsec = _STAMP.unpack(stamp)
    return sec + nsec * 1e-9


def _split_stamp(stamp: bytes) -> tuple[int, int]:
    return _STAMP.unpack(stamp)


# ------------------------------------------------------------------------ reading help
def _align(off: int, n: int) -> int:
    return off + ((-(off - 4)) % n)      # alignment counts from the end of the 4-byte header


def _string_end(data: bytes, off: int) -> int:
    """Offset just past a CDR string starting (4-aligned) at ``off``."""
    if off + 4 > len(data):
        raise CdrError('truncated string length')
    (n,) = _U32.unpack_from(data, off)
    end = off + 4 + n
    # A CDR string counts its terminating NUL, so 0 is not a valid length.
    if n == 0 or end > len(data) or data[end - 1] != 0:
        raise CdrError('truncated or unterminated string')
    return end


def _doubles(data: bytes, off: int) -> tuple[np.ndarray, int]:
    off = _align(off, 4)
    if off + 4 > len(data):
        raise CdrError('truncated sequence length')
    (n,) = _U32.unpack_from(data, off)
    off += 4
    if n:
        off = _align(off, 8)
    end = off + 8 * n
    if end > len(data):            # checked before the view: a lying count allocates nothing
        raise CdrError(f'float64 sequence of {n} overruns the buffer')
    return np.frombuffer(data, dtype='<f8', count=n, offset=off), end


def _generic(data: bytes, msg_type: Any) -> Any:
    try:
        return deserialize_message(data, msg_type)
    except Exception as exc:      # rclpy raises its own error types for bad buffers
        raise CdrError(f'not a {msg_type.__name__}: {exc}') from None


def _fast_ok(codec: str, data: bytes) -> bool:
    return FAST[codec] and len(data) >= 4 and data[:4] == CDR_LE


# ------------------------------------------------------------------------------ Proximity
def parse_proximity(data: bytes) -> tuple[bytes, int, np.ndarray, np.ndarray]:
    """(stamp as 8 bytes sec+nanosec, step, values (S,), true_values (S',)) of a Proximity.

    Raises CdrError for a truncated or malformed buffer.
    """
    return parse_proximity_auth(data)[:4]


def parse_proximity_auth(data: bytes) -> tuple[bytes, int, np.ndarray, np.ndarray, bytes,
                                               bytes]:
    """``parse_proximity`` and the reading's ``session`` (16 bytes) and ``auth`` (32)."""
    if not _fast_ok('proximity', data):
        msg = _generic(data, Proximity)
        return (stamp_of(msg.header.stamp), int(msg.step),
                np.asarray(msg.values, dtype=float), np.asarray(msg.true_values, dtype=float),
                bytes(msg.session), bytes(msg.auth))
    try:
        off = _string_end(data, 12)                    # header.frame_id
        off = _string_end(data, _align(off, 4))        # robot
        off = _align(off, 8)
        if off + 8 > len(data):
            raise CdrError('truncated step')
        (step,) = _U64.unpack_from(data, off)
        values, off = _doubles(data, off + 8)
        true, off = _doubles(data, off)
        end = off + links.SESSION_BYTES + links.READING_AUTH_BYTES
        if end > len(data):
            raise CdrError('truncated session or auth')
    except struct.error as exc:       # cannot happen after the checks; kept as a guard
        raise CdrError(str(exc)) from None
    return (bytes(data[4:12]), step, values, true, bytes(data[off:off + links.SESSION_BYTES]),
            bytes(data[off + links.SESSION_BYTES:end]))


def _find(data: bytes, needle: bytes, what: str) -> int:
    at = data.find(needle)
    if at < 0 or data.find(needle, at + 1) >= 0:
        raise RuntimeError(f'cannot locate {what} in the serialised template')
    return at


_SESSION_SENTINEL = bytes(range(0xC0, 0xC0 + 16))
_AUTH_SENTINEL = bytes(range(0xD0, 0xD0 + 32))


class ProximityTemplate:
    """All robots' Proximity messages as one pre-serialised buffer, patched in place.

    The layout of each message is fixed (names and sensor count never change), so the
    byte offsets of stamp, step, values, true_values, session and auth are found once by
    serialising a template with sentinel values; a step is then a few vectorised numpy
    writes (and, with link keys, one MAC per robot: links.reading_auth). Without a
    verified codec (``FAST['proximity']``) it keeps message objects and serialises them
    with rclpy instead.
    """

    def __init__(self, names: Sequence[str], frames: Sequence[str], n_sensors: int,
                 session: bytes = links.NO_SESSION,
                 keys: Sequence[bytes] | None = None) -> None:
        self.n, self.s = len(names), n_sensors
        self.names = list(names)
        self.session = bytes(session)
        self.keys = list(keys) if keys is not None else None
        self.fast = FAST['proximity']
        if not self.fast:
            self._msgs = []
            for name, frame in zip(names, frames):
                m = Proximity(robot=name)
                m.header.frame_id = frame
                m.session = list(self.session)
                self._msgs.append(m)
            self._data = [bytes(serialize_message(m)) for m in self._msgs]
            return
        s = n_sensors
        parts: list[bytes] = []
        stamp_at, step_at, values_at, true_at, self._auth_at = [], [], [], [], []
        base = 0
        for name, frame in zip(names, frames):
            msg = Proximity()
            msg.header.frame_id = frame
            msg.header.stamp.sec = 0x1A2B3C4D
            msg.header.stamp.nanosec = 0x5E6F7081
            msg.robot = name
            msg.step = 0x0123456789ABCDEF
            msg.values = array.array('d', (1.0e300 + i * 1e286 for i in range(s)))
            msg.true_values = array.array('d', (-1.0e300 - i * 1e286 for i in range(s)))
            msg.session = list(_SESSION_SENTINEL)
            msg.auth = list(_AUTH_SENTINEL)
            data = bytes(serialize_message(msg))
            if data[:4] != CDR_LE:
                raise RuntimeError('serialised Proximity is not little-endian CDR')
            stamp_at.append(base + _find(data, _STAMP.pack(0x1A2B3C4D, 0x5E6F7081), 'stamp'))
            step_at.append(base + _find(data, _U64.pack(0x0123456789ABCDEF), 'step'))
            if s:
                values_at.append(base + _find(data, _F64.pack(1.0e300), 'values'))
                true_at.append(base + _find(data, _F64.pack(-1.0e300), 'true_values'))
            else:
                values_at.append(0)
                true_at.append(0)
            at = _find(data, _SESSION_SENTINEL, 'session')
            data = data[:at] + self.session + data[at + 16:]
            at = _find(data, _AUTH_SENTINEL, 'auth')
            data = data[:at] + bytes(32) + data[at + 32:]
            self._auth_at.append(base + at)
            parts.append(data)
            base += len(data)
        self.buf = bytearray(b''.join(parts))
        self._u8 = np.frombuffer(self.buf, dtype=np.uint8)
        bounds = np.cumsum([0] + [len(p) for p in parts])
        self.slices = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self._mv = memoryview(self.buf)
        self._stamp_idx = np.asarray(stamp_at)[:, None] + np.arange(8)
        self._step_idx = np.asarray(step_at)[:, None] + np.arange(8)
        self._values_idx = np.asarray(values_at)[:, None] + np.arange(8 * s)
        self._true_idx = np.asarray(true_at)[:, None] + np.arange(8 * s)

    def fill(self, stamp: bytes, step: int, values: np.ndarray, true: np.ndarray) -> None:
        """Patch all messages: stamp (8 bytes, sec+nanosec LE), step, (N, S) arrays, and
        with keys each robot's auth."""
        if not self.fast:
            sec, nsec = _split_stamp(stamp)
            for k, m in enumerate(self._msgs):
                m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
                m.step = step
                m.values = np.asarray(values[k], dtype=float)
                m.true_values = np.asarray(true[k], dtype=float)
                if self.keys is not None:
                    m.auth = list(links.reading_auth(self.keys[k], self.session, m.robot,
                                                     stamp, step, m.values, m.true_values))
                self._data[k] = bytes(serialize_message(m))
            return
        u8 = self._u8
        u8[self._stamp_idx] = np.frombuffer(stamp, dtype=np.uint8)
        u8[self._step_idx] = np.frombuffer(_U64.pack(step), dtype=np.uint8)
        if self.s:
            u8[self._values_idx] = np.ascontiguousarray(values, dtype='<f8').view(
                np.uint8).reshape(self.n, 8 * self.s)
            u8[self._true_idx] = np.ascontiguousarray(true, dtype='<f8').view(
                np.uint8).reshape(self.n, 8 * self.s)
        if self.keys is not None:
            buf = self.buf
            for k, at in enumerate(self._auth_at):
                buf[at:at + 32] = links.reading_auth(
                    self.keys[k], self.session, self.names[k], stamp, step,
                    values[k] if self.s else (), true[k] if self.s else ())

    def message(self, k: int) -> bytes:
        if not self.fast:
            return self._data[k]
        a, b = self.slices[k]
        return bytes(self._mv[a:b])


# --------------------------------------------------------------------------- TrackedPoses
class TrackedPosesTemplate:
    """The TrackedPoses message as a pre-serialised buffer (fixed names, N poses), with
    the source's session and, given track keys (robot index order), one tag per robot
    (links.poses_tags)."""

    def __init__(self, names: Sequence[str], frame: str, session: bytes = links.NO_SESSION,
                 keys: Sequence[bytes] | None = None) -> None:
        self.names = list(names)
        self.session = bytes(session)
        self.keys = list(keys) if keys is not None else None
        n_tags = len(self.keys) * links.POSE_TAG_BYTES if self.keys is not None else 0
        self.fast = FAST['tracked_poses']
        if not self.fast:
            self._msg = TrackedPoses()
            self._msg.header.frame_id = frame
            self._msg.poses = [RobotPose2D(name=n) for n in names]
            self._msg.session = list(self.session)
            return
        msg = TrackedPoses()
        msg.header.frame_id = frame
        msg.header.stamp.sec = 0x1A2B3C4D
        msg.header.stamp.nanosec = 0x5E6F7081
        sentinels = [1.0e300 + k * 1e290 for k in range(len(names))]
        msg.poses = [RobotPose2D(name=n, x=v, y=0.0, theta=0.0)
                     for n, v in zip(names, sentinels)]
        msg.session = list(_SESSION_SENTINEL)
        msg.tags = [0xEE] * n_tags
        data = bytes(serialize_message(msg))
        if data[:4] != CDR_LE:
            raise RuntimeError('serialised TrackedPoses is not little-endian CDR')
        self._stamp_at = _find(data, _STAMP.pack(0x1A2B3C4D, 0x5E6F7081), 'stamp')
        pose_at = [_find(data, _F64.pack(v), 'pose') for v in sentinels]
        at = _find(data, _SESSION_SENTINEL, 'session')
        data = data[:at] + self.session + data[at + 16:]
        self._tags_at = len(data) - n_tags      # the last field: nothing follows it
        self.buf = bytearray(data)
        self._u8 = np.frombuffer(self.buf, dtype=np.uint8)
        self._pose_idx = np.asarray(pose_at, dtype=int).reshape(-1, 1) + np.arange(24)

    def fill(self, stamp: bytes, poses: np.ndarray) -> bytes:
        """Serialised message for an (N, 3) pose array (x, y, theta)."""
        tags = (links.poses_tags(self.keys, self.session,
                                 links.poses_bytes(stamp, self.names, poses))
                if self.keys is not None else b'')
        if not self.fast:
            m = self._msg
            m.header.stamp.sec, m.header.stamp.nanosec = _split_stamp(stamp)
            for pose, (x, y, th) in zip(m.poses, np.asarray(poses, dtype=float).tolist()):
                pose.x, pose.y, pose.theta = x, y, th
            m.tags = list(tags)
            return bytes(serialize_message(m))
        self._u8[self._stamp_at:self._stamp_at + 8] = np.frombuffer(stamp, dtype=np.uint8)
        if len(self._pose_idx):
            self._u8[self._pose_idx] = np.ascontiguousarray(poses, dtype='<f8').view(
                np.uint8).reshape(-1, 24)
        if tags:
            self.buf[self._tags_at:self._tags_at + len(tags)] = tags
        return bytes(self.buf)


# ---------------------------------------------------------------------------------- Clock
def encode_clock(stamp: bytes) -> bytes:
    """A serialised rosgraph_msgs/Clock: the encapsulation header and the stamp."""
    if not FAST['clock']:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = _split_stamp(stamp)
        return bytes(serialize_message(msg))
    return CDR_LE + stamp


# --------------------------------------------------------------------------- TwistStamped
def parse_twist_stamped(data: bytes) -> tuple[bytes, float, float, bytes]:
    """(stamp as 8 LE bytes, linear.x, angular.z, header.frame_id as bytes) of a
    serialised TwistStamped (the frame carries the command's tag, see auth.py).

    Raises CdrError for a truncated or malformed buffer.
    """
    if not _fast_ok('twist_stamped', data):
        msg = _generic(data, TwistStamped)
        return (stamp_of(msg.header.stamp), msg.twist.linear.x, msg.twist.angular.z,
                msg.header.frame_id.encode())
    if len(data) < 16:
        raise CdrError('truncated TwistStamped header')
    _, _, strlen = _TWIST_HEAD.unpack_from(data, 4)
    off = _align(16 + strlen, 8)               # doubles are 8-aligned from the CDR body
    if strlen == 0 or off + 48 > len(data) or data[15 + strlen] != 0:
        raise CdrError('truncated TwistStamped')
    v = _SIX_D.unpack_from(data, off)
    return bytes(data[4:12]), v[0], v[5], bytes(data[16:15 + strlen])


class TwistStampedTemplate:
    """A serialised TwistStamped whose stamp, linear.x and angular.z are patched in place.

    With a ``key`` (the robot's link key) the frame is ``<frame_id>#<tag>`` and ``set``
    writes the command's tag in the given bridge session (links.command_tag): the bridge
    accepts only commands of this robot's key and of its own session. Without a verified
    codec it fills a message object and lets rclpy serialise it.
    """

    def __init__(self, frame_id: str, key: bytes | None = None) -> None:
        self._key = key
        self._frame = frame_id
        self.fast = FAST['twist_stamped']
        if not self.fast:
            self._msg = TwistStamped()
            self._msg.header.frame_id = frame_id
            return
        msg = TwistStamped()
        if key is not None:
            frame_id = f'{frame_id}{links.CMD_TAG_SEP}' + '0' * (2 * links.CMD_TAG_BYTES)
        msg.header.frame_id = frame_id
        msg.twist.linear.x = 1.2345e300
        msg.twist.angular.z = -1.2345e300
        data = bytes(serialize_message(msg))
        if data[:4] != CDR_LE:
            raise RuntimeError('serialised TwistStamped is not little-endian CDR')
        self._lin = _find(data, _F64.pack(1.2345e300), 'linear.x')
        self._ang = _find(data, _F64.pack(-1.2345e300), 'angular.z')
        self._tag = 16 + len(frame_id) - 2 * links.CMD_TAG_BYTES
        self.buf = bytearray(data)
        self.set(b'\x00' * 8, 0.0, 0.0)

    def set(self, stamp: bytes, linear: float, angular: float,
            session: bytes = links.NO_SESSION) -> bytes:
        if not self.fast:
            m = self._msg
            m.header.stamp.sec, m.header.stamp.nanosec = _split_stamp(stamp)
            m.twist.linear.x, m.twist.angular.z = float(linear), float(angular)
            if self._key is not None:
                tag = links.command_tag(self._key, session, stamp, linear, angular)
                m.header.frame_id = f'{self._frame}{links.CMD_TAG_SEP}{tag}'
            return bytes(serialize_message(m))
        buf = self.buf
        buf[4:12] = stamp
        _F64.pack_into(buf, self._lin, linear)
        _F64.pack_into(buf, self._ang, angular)
        if self._key is not None:
            tag = links.command_tag(self._key, session, stamp, linear, angular).encode()
            buf[self._tag:self._tag + len(tag)] = tag
        return bytes(buf)


# -------------------------------------------------------------------------- PersonalBests
def parse_pbest_header(data: bytes) -> tuple[str, int, int, int, int, bool, int, int]:
    """(robot, robot_index, epoch, iteration, round, final, seq, tag_at) of a serialised
    PersonalBests; ``tag_at`` is the offset of the 64 ``auth`` bytes (-1: a big-endian
    message, or no verified codec: it cannot be checked and so is never authentic).

    Reads only the fixed fields before the candidates (a few microseconds), so a flood of
    messages can be sorted and authenticated per sender before any of them is fully
    deserialised. Raises CdrError for a truncated or malformed buffer.
    """
    if not _fast_ok('pbest_header', data):
        m = _generic(data, PersonalBests)
        return m.robot, m.robot_index, m.epoch, m.iteration, m.round, m.final, m.seq, -1
    off = _string_end(data, 12)                    # header.frame_id
    start = _align(off, 4)
    off = _string_end(data, start)                 # robot
    try:
        robot = bytes(data[start + 4:off - 1]).decode('utf-8')
    except UnicodeError:
        raise CdrError('robot name is not UTF-8') from None
    seq_at = _align(off, 8)
    tag_at = seq_at + 8
    if tag_at + auth.TAG_BYTES + _PBEST_KEY.size > len(data):
        raise CdrError('truncated PersonalBests header')
    (seq,) = _U64.unpack_from(data, seq_at)
    idx, epoch, iteration, rnd, final = _PBEST_KEY.unpack_from(data, tag_at + auth.TAG_BYTES)
    return robot, idx, epoch, iteration, rnd, bool(final), seq, tag_at


def sign_pbest(data: bytes, signer: auth.Signer) -> bytes:
    """``data`` (a serialised PersonalBests, little-endian) with the next ``seq`` of
    ``signer`` and its tag filled in."""
    *_, tag_at = parse_pbest_header(data)
    if tag_at < 0:
        raise CdrError('only little-endian CDR with a verified codec can be signed')
    buf = bytearray(data)
    _U64.pack_into(buf, tag_at - 8, signer.next_seq())
    buf[tag_at:tag_at + auth.TAG_BYTES] = signer.tag(bytes(buf), tag_at)
    return bytes(buf)


# -------------------------------------------------------------------------- LearnerStatus
def parse_status_tail(data: bytes) -> tuple[int, int]:
    """(seq, tag_at) of a serialised LearnerStatus or BridgeStatus: ``seq`` and ``auth``
    are their last fields (LearnerStatus.msg, BridgeStatus.msg), so the signature is the last 64 bytes and seq the 8
    before (uint8[64] needs no alignment, so no padding follows seq). ``tag_at`` -1: not
    little-endian CDR (never authentic). CdrError for a buffer too short to hold them."""
    if len(data) < 4 + 8 + auth.TAG_BYTES:
        raise CdrError('truncated status')
    tag_at = len(data) - auth.TAG_BYTES
    if bytes(data[:4]) != CDR_LE:
        return 0, -1
    (seq,) = _U64.unpack_from(data, tag_at - 8)
    return seq, tag_at


def sign_status(data: bytes, signer: auth.Signer) -> bytes:
    """``data`` (a serialised LearnerStatus or BridgeStatus, little-endian, ``auth`` zero)
    with the next ``seq`` of ``signer`` (its label: b'status', b'bridge_status') and its
    signature filled in."""
    _, tag_at = parse_status_tail(data)
    if tag_at < 0:
        raise CdrError('only little-endian CDR can be signed')
    buf = bytearray(data)
    _U64.pack_into(buf, tag_at - 8, signer.next_seq())
    buf[tag_at:] = signer.tag(bytes(buf), tag_at)
    return bytes(buf)


def bridge_status_ok(verifier: auth.Verifier, data: bytes) -> bool:
    """True if ``data`` (a serialised BridgeStatus) is signed by the bridge and new;
    otherwise False (counted in ``verifier``)."""
    try:
        seq, tag_at = parse_status_tail(data)
    except CdrError:
        seq, tag_at = 0, -1
    return verifier.check(auth.BRIDGE, seq, data, tag_at) is None


def verified_status(verifier: auth.Verifier, robot: str, data: bytes) -> Any:
    """The LearnerStatus in ``data`` (serialised) if it is signed by ``robot``'s learner,
    new, and claims that robot; None otherwise (counted in ``verifier``)."""
    try:
        seq, tag_at = parse_status_tail(data)
    except CdrError:
        seq, tag_at = 0, -1
    if verifier.check(robot, seq, data, tag_at) is not None:
        return None
    msg = _generic(data, LearnerStatus)
    if msg.robot != robot:               # signed, but for another robot's topic
        verifier.count('bad tag')
        return None
    return msg


# ----------------------------------------------------------------- start-up verification
def _check_proximity() -> None:
    rng = np.random.default_rng(7)
    names, frames = ['robot_0', 'robot_123'], ['robot_0/base_link', 'f']
    session = bytes(range(100, 116))
    keys = [b'\x01' * 32, b'\x02' * 32]
    for s in (0, 5, 8):
        tpl = ProximityTemplate(names, frames, s, session, keys)
        values, true = rng.uniform(0, 1, (2, s)), rng.uniform(0, 1, (2, s))
        stamp = stamp_bytes(1234, 567_000_001)
        tpl.fill(stamp, 2**40 + 3, values, true)
        for k, (name, frame) in enumerate(zip(names, frames)):
            want = Proximity(robot=name, step=2**40 + 3)
            want.header.frame_id = frame
            want.header.stamp.sec, want.header.stamp.nanosec = 1234, 567_000_001
            want.values, want.true_values = values[k].tolist(), true[k].tolist()
            want.session = list(session)
            want.auth = list(links.reading_auth(keys[k], session, name, stamp, 2**40 + 3,
                                                values[k], true[k]))
            data = tpl.message(k)
            ref = bytes(serialize_message(want))
            if len(data) != len(ref) or deserialize_message(data, Proximity) != want:
                raise AssertionError(f'encoded Proximity ({s} sensors) differs from rclpy')
            got = parse_proximity_auth(ref)
            if (got[0] != stamp or got[1] != want.step or got[2].tolist() != list(want.values)
                    or got[3].tolist() != list(want.true_values) or got[4] != session
                    or got[5] != bytes(want.auth)):
                raise AssertionError(f'parsed Proximity ({s} sensors) differs from rclpy')
    # Values only, true_values empty (hardware readings).
    want = Proximity(robot='r', step=1)
    want.values = [0.25, 0.5, 0.75]
    got = parse_proximity(bytes(serialize_message(want)))
    if got[2].tolist() != [0.25, 0.5, 0.75] or got[3].size:
        raise AssertionError('parsed Proximity without true_values differs from rclpy')


def _check_twist() -> None:
    key0 = bytes(range(auth.KEY_BYTES))
    for frame, key in (('robot_3/base_link', None), ('a', None), ('', None),
                       ('robot_0/base_link', key0)):
        stamp = stamp_bytes(7, 128_000_000)
        session = bytes(range(16))
        tpl = TwistStampedTemplate(frame, key)
        data = tpl.set(stamp, 0.125, -2.5, session)
        want = TwistStamped()
        want.header.frame_id = (f'{frame}{links.CMD_TAG_SEP}'
                                f'{links.command_tag(key, session, stamp, 0.125, -2.5)}'
                                if key else frame)
        want.header.stamp.sec, want.header.stamp.nanosec = 7, 128_000_000
        want.twist.linear.x, want.twist.angular.z = 0.125, -2.5
        ref = bytes(serialize_message(want))
        if len(data) != len(ref) or deserialize_message(data, TwistStamped) != want:
            raise AssertionError(f'encoded TwistStamped (frame {frame!r}) differs from rclpy')
        if parse_twist_stamped(ref) != (stamp, 0.125, -2.5, want.header.frame_id.encode()):
            raise AssertionError(f'parsed TwistStamped (frame {frame!r}) differs from rclpy')


def _check_poses() -> None:
    session = bytes(range(3, 19))
    for names, keyed in ((['robot_0', 'robot_12', 'r'], True), ([], False), (['a'], False)):
        keys = [bytes([k + 1]) * 32 for k in range(len(names))] if keyed else None
        tpl = TrackedPosesTemplate(names, 'arena', session, keys)
        poses = np.arange(3 * len(names), dtype=float).reshape(-1, 3) * 0.25
        data = tpl.fill(stamp_bytes(3, 5), poses)
        want = TrackedPoses()
        want.header.frame_id = 'arena'
        want.header.stamp.sec, want.header.stamp.nanosec = 3, 5
        want.poses = [RobotPose2D(name=n, x=x, y=y, theta=t)
                      for n, (x, y, t) in zip(names, poses.tolist())]
        want.session = list(session)
        if keys:
            want.tags = list(links.poses_tags(keys, session, links.poses_bytes(
                stamp_bytes(3, 5), names, poses)))
        if (len(data) != len(serialize_message(want))
                or deserialize_message(data, TrackedPoses) != want):
            raise AssertionError('encoded TrackedPoses differs from rclpy')


def _check_clock() -> None:
    want = Clock()
    want.clock.sec, want.clock.nanosec = 42, 999_999_999
    if encode_clock(stamp_bytes(42, 999_999_999)) != bytes(serialize_message(want)):
        raise AssertionError('encoded Clock differs from rclpy')


def _check_pbest() -> None:
    from swarm_msgs.msg import Candidate
    for robot, frame in (('robot_2', ''), ('robot_123', 'some/frame')):
        msg = PersonalBests(robot=robot, robot_index=2, epoch=3, iteration=41, round=5,
                            final=True, seq=2**50 + 1)
        msg.header.frame_id = frame
        msg.auth = list(range(64))
        msg.candidates = [Candidate(particle=1, born=0, position=[0.5] * 4, count=2)]
        data = bytes(serialize_message(msg))
        head = parse_pbest_header(data)
        if head[:7] != (robot, 2, 3, 41, 5, True, 2**50 + 1) or \
                data[head[7]:head[7] + 64] != bytes(range(64)):
            raise AssertionError('parsed PersonalBests header differs from rclpy')


_CHECKS: dict[str, Callable[[], None]] = {
    'proximity': _check_proximity, 'twist_stamped': _check_twist,
    'tracked_poses': _check_poses, 'clock': _check_clock, 'pbest_header': _check_pbest,
}


def verify(codecs: Iterable[str] | None = None) -> dict[str, str]:
    """Check codecs against rclpy's serialisation of sample messages; a codec that
    disagrees takes the generic path from now on. Returns {codec: problem}."""
    for name in (CODECS if codecs is None else codecs):
        FAST[name] = True
        try:
            _CHECKS[name]()
            MISMATCHES.pop(name, None)
        except Exception as exc:    # any failure means: do not trust the fast path
            FAST[name] = False
            MISMATCHES[name] = f'{type(exc).__name__}: {exc}'
    return {n: MISMATCHES[n] for n in (CODECS if codecs is None else codecs) if n in MISMATCHES}


def check(warn: Callable[[str], Any], codecs: Iterable[str]) -> bool:
    """For a node at start-up: one warning if any of its codecs failed ``verify()``
    (they then run on rclpy's generic serialisation). True if all are verified."""
    bad = {n: MISMATCHES[n] for n in codecs if not FAST[n]}
    if bad:
        warn('hand-written CDR codec(s) disagree with rclpy, using its generic '
             '(slower) serialisation instead: ' + '; '.join(f'{n}: {p}' for n, p in bad.items()))
    return not bad


verify()
