"""Authenticated control requests (pause, reset, ...): who may change a run (ROS-free).

A control request (``swarm_msgs/srv/Pause``, ``swarm_msgs/srv/Reset``) carries ``seq`` (ns
of the caller's wall clock, increasing) and ``auth`` = ``keyring.mac(operator key,
b'control', service name, fields, seq)``. The service name is in the tag, so a pause never
verifies as a reset; ``fields`` are the request's own fields (``pause_fields``).

The serving bridge (``Gate``) accepts a request only when its tag verifies under the
operator key and its seq is fresh: above the last accepted one (``keyring.SeqWindow``), at
most the allowed clock skew ahead, and not older than the bridge's own start. So a request
recorded in an earlier bridge session (before a ``--resume``) is refused too, though the
bridge's replay window starts empty. Everything else is refused with a reason and counted.

The operator's tools (launcher, recorder, ``scripts/ros2 bridge``) sign with ``Signer``;
the key comes from the operator's key file (``load_operator_key``).
"""
from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import Callable, Optional

from . import keyring

LABEL = b'control'
OPERATOR = 'operator'          # the one sender of control requests (the replay window's key)
AUTH_BYTES = 32
# Why a request was refused (Gate.refused counts by these).
REASONS = ('unauthenticated', 'replayed', 'ahead', 'before_start')
_REASON_TEXT = {
    'unauthenticated': 'its tag does not verify under the operator key',
    'replayed': 'its seq is not above the last accepted one (a replay)',
    'ahead': 'its seq is further ahead of the bridge clock than the allowed skew',
    'before_start': 'its seq is older than this bridge session (recorded before a restart)',
    'no_key': 'the bridge holds no operator key, so it serves no one (auth is on)',
}


def pause_fields(data: bool) -> bytes:
    """The signed fields of a pause request: 1 pauses, 0 resumes."""
    return b'\x01' if data else b'\x00'


def reset_fields() -> bytes:
    return b''


def tag(key: bytes, service: str, fields: bytes, seq: int) -> bytes:
    """The ``auth`` of a request to ``service`` (its absolute name, e.g. /bridge/pause)."""
    return keyring.mac(key, LABEL, service.encode(), fields, struct.pack('>Q', seq))


def load_operator_key(path: str | Path) -> bytes:
    """The operator key of a key file (keyring format; the operator's own file, or a
    bridge's, which holds it too). keyring.KeysError (one line) if it has none."""
    return keyring.load(path).operator_key()


def reason_text(reason: str) -> str:
    return _REASON_TEXT.get(reason, reason)


class Signer:
    """Signs an operator's requests; seqs strictly increase even within one ns."""

    def __init__(self, key: bytes, clock: Callable[[], int] = time.time_ns) -> None:
        self.key = bytes(key)
        self.clock = clock
        self._last = 0

    def sign(self, service: str, fields: bytes) -> tuple[int, bytes]:
        """(seq, auth) for one request."""
        seq = max(self.clock(), self._last + 1)
        self._last = seq
        return seq, tag(self.key, service, fields, seq)


class Gate:
    """The serving side: ``check`` says None (accept) or why a request is refused, and
    counts refusals per reason. ``key`` None: closed, every request is refused."""

    def __init__(self, key: Optional[bytes], max_ahead_ns: int,
                 clock: Callable[[], int] = time.time_ns,
                 start_ns: Optional[int] = None) -> None:
        self.key = None if key is None else bytes(key)
        self.window = keyring.SeqWindow(max_ahead_ns, clock)
        # The session's start: requests signed before it belong to an earlier session.
        self.start_ns = clock() if start_ns is None else int(start_ns)
        self.accepted = 0
        self.refused: dict[str, int] = {}

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())

    def check(self, service: str, fields: bytes, seq: int, auth: bytes) -> Optional[str]:
        reason = self._reason(service, fields, int(seq), bytes(auth))
        if reason is None:
            self.accepted += 1
        else:
            self.refused[reason] = self.refused.get(reason, 0) + 1
        return reason

    def _reason(self, service: str, fields: bytes, seq: int, auth: bytes) -> Optional[str]:
        if self.key is None:
            return 'no_key'
        # The tag first (cheap, and nothing unauthenticated may touch the window).
        if len(auth) != AUTH_BYTES or not keyring.mac_ok(self.key, auth, LABEL,
                                                         service.encode(), fields,
                                                         struct.pack('>Q', seq)):
            return 'unauthenticated'
        if seq <= self.start_ns:
            return 'before_start'
        return self.window.check(OPERATOR, seq)
