"""Authenticated links between a bridge and its learners, bound to the bridge's session
(ROS-free; the nodes only call these).

A bridge (sim or hardware) draws ``keyring.new_session()`` at every start, ``--resume``
included. With the link key of robot k (shared by robot k's learner and the bridge that
drives it; no other learner holds it):

* readings (Proximity, RangeBearing) carry ``session`` and ``auth`` =
  ``keyring.mac(link, b'reading' | b'rab', session, robot, stamp, fields...)``;
* commands (TwistStamped) carry in ``header.frame_id`` ``robot_<k>/base_link#<tag hex>``,
  tag = ``keyring.mac(link, b'cmd', session, stamp, linear, angular)[:16]``, the session
  being the one of the reading the learner answers. A command of another session never
  verifies, so commands captured before a ``--resume`` are refused after it;
* tracked poses carry ``session`` and one 16-byte tag per robot (robot index order),
  ``keyring.mac(track key of robot k, b'poses', session, stamp, poses)[:16]``, so the
  pose source needs no link key and each learner checks only its own tag.

``ReadingGate`` is the learner's rule for readings (verify first, then session and step);
``PublisherWatch`` the bridge's departure rule that an outside publisher cannot hide.

The keys come from each process's own key file (``keyring.Keyring``: ``link(robot)``,
``track(robot)``).
"""
from __future__ import annotations

import hashlib
import hmac
import struct
from functools import lru_cache
from typing import Iterable, Optional, Sequence, Union

import numpy as np

from . import keyring

SESSION_BYTES = keyring.SESSION_BYTES
READING_AUTH_BYTES = 32
CMD_TAG_BYTES = 16
POSE_TAG_BYTES = 16
CMD_TAG_SEP = '#'
NO_SESSION = b'\x00' * SESSION_BYTES
_TWO_D = struct.Struct('<dd')
_U64 = struct.Struct('<Q')
_U32 = struct.Struct('<I')
_POSE = struct.Struct('<3d')

@lru_cache(maxsize=1024)
def _keyed(key: bytes, label: bytes):
    return hmac.new(key, label + b'\x00', hashlib.sha256)


def _mac(key: bytes, label: bytes, *parts: bytes) -> bytes:
    """``keyring.mac``, from a cached keyed state (the key schedule once per key and
    label, not per message: the hot paths tag every reading and pose of every step)."""
    h = _keyed(bytes(key), label).copy()
    for p in parts:
        h.update(_U32.pack(len(p)))
        h.update(p)
    return h.digest()


def _f64(values) -> bytes:
    return np.ascontiguousarray(values, dtype='<f8').tobytes()


# ------------------------------------------------------------------ readings
def reading_auth(key: bytes, session: bytes, robot: str, stamp: bytes, step: int,
                 values, true_values) -> bytes:
    """The 32-byte ``auth`` of a Proximity (``values``, ``true_values``: float arrays)."""
    return _mac(key, b'reading', bytes(session), robot.encode(), bytes(stamp),
                       _U64.pack(step), _f64(values), _f64(true_values))


def rab_auth(key: bytes, session: bytes, robot: str, stamp: bytes, names: Sequence[str],
             ranges, bearings) -> bytes:
    """The 32-byte ``auth`` of a RangeBearing."""
    return _mac(key, b'rab', bytes(session), robot.encode(), bytes(stamp),
                       '\n'.join(names).encode(), _f64(ranges), _f64(bearings))


def rab_ok(key: bytes, session: bytes, auth: bytes, robot: str, stamp: bytes,
           names: Sequence[str], ranges, bearings) -> bool:
    auth = bytes(auth)
    return len(auth) == READING_AUTH_BYTES and hmac.compare_digest(
        auth, rab_auth(key, session, robot, stamp, names, ranges, bearings))


def later(session: bytes, than: bytes) -> bool:
    """``session`` started after ``than`` (keyring.new_session orders by start time)."""
    return keyring.session_start_ns(session) > keyring.session_start_ns(than)


class ReadingGate:
    """A learner's check of its readings: a reading is used only if its ``auth``
    verifies under the link key (so an outsider's reading never changes the learner's
    state or step); then, within the session it knows, a step below the highest one seen
    is a replay; a verified reading of a LATER session means the bridge restarted; an
    earlier (or same-time, other) session is a replay. Drops are counted."""

    OK, RESTARTED, UNAUTHENTICATED, REPLAYED = 'ok', 'restarted', 'unauthenticated', 'replayed'

    def __init__(self, key: bytes) -> None:
        self.key = key
        self.session: Optional[bytes] = None
        self.top_step = -1
        self.unauthenticated = 0
        self.replayed = 0

    def check(self, session: bytes, auth: bytes, expected: bytes, step: int) -> str:
        """``expected``: the auth computed for the reading's fields (``reading_auth``);
        the caller computes it only after the cheap checks (size, session bytes)."""
        if len(auth) != READING_AUTH_BYTES or not hmac.compare_digest(bytes(auth), expected):
            self.unauthenticated += 1
            return self.UNAUTHENTICATED
        session = bytes(session)
        if self.session is None or session == self.session:
            if self.session is not None and step < self.top_step:
                self.replayed += 1
                return self.REPLAYED
            self.session = session
            self.top_step = max(self.top_step, step)
            return self.OK
        if later(session, self.session):
            return self.RESTARTED
        self.replayed += 1
        return self.REPLAYED

    def plausible_session(self, session: bytes) -> bool:
        """Cheap pre-check before the MAC: a session that is neither the current one nor
        later cannot pass (a flood with random session bytes costs no MAC)."""
        if len(session) != SESSION_BYTES:
            return False
        return self.session is None or session == self.session or later(session, self.session)

    def reject_early(self) -> None:
        """Count a reading dropped by a cheap check (wrong size, old session)."""
        self.unauthenticated += 1


# ------------------------------------------------------------------ commands
def command_tag(key: bytes, session: bytes, stamp: bytes, linear: float,
                angular: float) -> str:
    """Hex tag of one wheel command in ``session`` (``stamp``: 8 CDR bytes)."""
    return _mac(key, b'cmd', bytes(session), bytes(stamp),
                       _TWO_D.pack(linear, angular))[:CMD_TAG_BYTES].hex()


def command_ok(key: bytes, session: bytes, frame: Union[str, bytes], stamp: bytes,
               linear: float, angular: float) -> bool:
    """True if ``frame`` (header.frame_id) carries this command's tag in ``session``.
    The tag's length is checked before any MAC is computed."""
    if isinstance(frame, (bytes, bytearray, memoryview)):
        frame = bytes(frame)
        sep = frame.rfind(b'#')
        tag = frame[sep + 1:].decode('ascii', 'replace') if sep >= 0 else ''
    else:
        sep = frame.rfind(CMD_TAG_SEP)
        tag = frame[sep + 1:] if sep >= 0 else ''
    if sep < 0 or len(tag) != 2 * CMD_TAG_BYTES:
        return False
    return hmac.compare_digest(tag, command_tag(key, session, stamp, linear, angular))


# ------------------------------------------------------------------ poses
def poses_bytes(stamp: bytes, names: Iterable[str], poses) -> bytes:
    """The canonical bytes a poses tag covers: stamp, then name and (x, y, theta) of
    each pose in message order."""
    out = [bytes(stamp)]
    for name, (x, y, th) in zip(names, np.asarray(poses, dtype=float).reshape(-1, 3).tolist()):
        out.append(name.encode() + b'\x00' + _POSE.pack(x, y, th))
    return b''.join(out)


def poses_tags(track_keys: Sequence[bytes], session: bytes, data: bytes) -> bytes:
    """16 bytes per robot, robot index order (``data``: ``poses_bytes``)."""
    return b''.join(_mac(k, b'poses', bytes(session), data)[:POSE_TAG_BYTES]
                    for k in track_keys)


def pose_tag_ok(key: bytes, index: int, session: bytes, tags: bytes, data: bytes) -> bool:
    """Robot ``index``'s tag in ``tags`` verifies under its track key."""
    tag = bytes(tags[index * POSE_TAG_BYTES:(index + 1) * POSE_TAG_BYTES])
    return len(tag) == POSE_TAG_BYTES and hmac.compare_digest(
        tag, _mac(key, b'poses', bytes(session), data)[:POSE_TAG_BYTES])


# ------------------------------------------------------------------ departures
class PublisherWatch:
    """Whether robot k's learner has left, by its cmd_vel publisher, so that an outside
    publisher on the same topic cannot hide the departure.

    ROS gives no publisher id with a message, so the learner's publisher is found by
    elimination: at each look after an authenticated command arrived, the candidates
    are the publishers present then (intersected over such looks; the learner's is
    always among them). The learner has left when a candidate is gone. An outside
    publisher present through every such look and then gone can cause a false
    departure, which the robot's next current-step command undoes (it is live again)."""

    def __init__(self) -> None:
        self.candidates: Optional[set] = None
        self._authenticated = False

    def authenticated(self) -> None:
        """An authenticated command of this robot arrived."""
        self._authenticated = True

    def look(self, present: Iterable) -> bool:
        """``present``: ids of the topic's publishers now. True once, when it left."""
        present = set(present)
        if self.candidates is not None and not self.candidates <= present:
            self.candidates = None
            self._authenticated = False
            return True
        if self._authenticated and present:
            self.candidates = (present if self.candidates is None
                               else self.candidates & present)
            self._authenticated = False
        return False
