"""Message authentication of the learners (ROS-free; the nodes only call it).

There is no DDS Security in the PyPI wheels (docs/architecture.md section 2), so the
learners and bridges authenticate what matters themselves, with the per-process key files
of ``keyring.py`` (one file per process, holding only what that process needs):

* ``/swarm/pbest`` and a learner's status (``/robot_<k>/status``): each message carries
  ``seq`` (the sender's wall clock in ns, strictly increasing) and ``auth``, the sender's
  Ed25519 signature (64 bytes, ``keyring.sign``) of a label (``b'pbest'``, ``b'status'``:
  a signature made for one kind never verifies as the other) and the serialised message
  without the ``auth`` bytes. Receivers hold only the senders' PUBLIC keys, so a learner
  that holds its own key file can speak for itself only. A receiver drops and counts
  messages without a signature (or from a sender without a public key), with a signature
  that does not verify under the claimed sender's public key (tampered, or signed by
  someone else), with a ``seq`` not above the last one it accepted from that sender
  (replayed), and with a ``seq`` more than ``max_clock_skew_s`` ahead of its own clock
  (``ahead``: ``keyring.SeqWindow``; such a seq does not advance the window, so a forged
  seq near 2**63 cannot silence the real sender).
* ``/bridge/status``: the same layout (``seq``, ``auth`` last), signed by the sim
  bridge's Ed25519 key (label ``b'bridge_status'``); a learner counts only a verified one
  as a sign that the bridge is alive (the rest: ``bridge_status_rejected``).
* Commands, readings and poses (per step, so MACs under pairwise keys, bound to the
  bridge's session): ``links.py``.

A robot that holds its own key can still lie about its fitness, which the final-pool
confirmation handles (learning/learner.py).
"""
from __future__ import annotations

import time
from typing import Callable, Mapping, Optional

from . import keyring
from .keyring import KeysError, Keyring  # noqa: F401  (re-exported for the loaders)

KEY_BYTES = keyring.KEY_BYTES
TAG_BYTES = keyring.SIGNATURE_BYTES      # /swarm/pbest and status: an Ed25519 signature
NO_TAG = b'\x00' * TAG_BYTES
PBEST, STATUS = b'pbest', b'status'      # signature labels
BRIDGE_STATUS = b'bridge_status'         # /bridge/status, signed by the bridge's key
BRIDGE = 'bridge'                        # the owner (and public key name) of the sim bridge


def load_own(path: str, owner: str, auth_on: bool = True) -> Optional[Keyring]:
    """The keys of ``owner`` from its own key file (None with auth off). KeysError (one
    line, naming the file) when it is missing, malformed, readable by others or another
    process's file; ``need_*`` of the caller check that the keys it uses are there."""
    if not auth_on:
        return None
    if not path:
        raise KeysError(f'auth is on but no keys_file is given (the launcher writes '
                        f'keys/{owner}{keyring.SUFFIX} into the run folder); set keys_file, '
                        f'or auth:=false to run unauthenticated')
    return keyring.load(path, owner)


def need(ring: Keyring, links: tuple = (), public: tuple = (), signing: bool = False) -> None:
    """KeysError (one line) unless ``ring`` holds these keys (checked at start-up, not at
    the first message)."""
    for name in links:
        ring.link(name)
    for name in public:
        ring.public_key(name)
    if signing:
        ring.signing_key()


def max_ahead_ns(max_clock_skew_s: float) -> int:
    return int(round(float(max_clock_skew_s) * 1e9))


def _signed_bytes(label: bytes, data: bytes, tag_at: int) -> bytes:
    return label + b'\x00' + bytes(data[:tag_at]) + bytes(data[tag_at + TAG_BYTES:])


# ------------------------------------------------------------------ signatures
class Signer:
    """Signs one sender's messages with its Ed25519 key; ``seq`` grows strictly, across
    restarts too (it starts from the wall clock in ns, so a restarted learner is never
    taken for a replay)."""

    def __init__(self, signing_key: bytes, label: bytes = PBEST) -> None:
        self.key = bytes(signing_key)
        self.label = label
        self.last_seq = 0

    def next_seq(self) -> int:
        self.last_seq = max(self.last_seq + 1, time.time_ns())
        return self.last_seq

    def tag(self, data: bytes, tag_at: int) -> bytes:
        """Signature of serialised ``data`` without its ``auth`` bytes at ``tag_at``."""
        return keyring.sign(self.key, _signed_bytes(self.label, data, tag_at))


_COUNTER = {'unauthenticated': 'unauthenticated', 'bad tag': 'bad_tag', 'replayed': 'replayed',
            'ahead': 'ahead'}


class Verifier:
    """Checks one kind of signed message (``label``) against the claimed sender's public
    key and a replay window; counts drops (``counts()``, keys ``<prefix>_<why>``)."""

    def __init__(self, public: Mapping[str, bytes], max_ahead: int,
                 clock: Callable[[], int] = time.time_ns, label: bytes = PBEST,
                 prefix: str = 'pbest') -> None:
        self.public = dict(public)
        self.window = keyring.SeqWindow(max_ahead, clock)
        self.label, self.prefix = label, prefix
        self.unauthenticated = 0     # no signature, or a sender without a public key
        self.bad_tag = 0             # tampered, or signed by someone else
        self.replayed = 0            # seq not above the last accepted one of the sender
        self.ahead = 0               # seq too far ahead of this clock (window not advanced)

    def check(self, sender: str, seq: int, data: bytes, tag_at: int,
              count: bool = True) -> str | None:
        """None if ``data`` (a serialised message claiming ``sender``, signature at
        ``tag_at``) is authentic and new (then its seq is remembered); otherwise why it was
        dropped, counted unless ``count`` is false (a second copy of what another reader
        counts). ``tag_at`` < 0: the message could not be laid out (big-endian), so
        unauthenticated. A seq too far ahead, or not above the sender's last accepted one,
        is dropped before the signature is checked (cheap, and it cannot be accepted
        whoever signed it): only a fresh seq costs an Ed25519 verify."""
        tag = bytes(data[tag_at:tag_at + TAG_BYTES]) if tag_at >= 0 else NO_TAG
        public = self.public.get(sender)
        w = self.window
        if public is None or len(tag) != TAG_BYTES or tag == NO_TAG:
            why = 'unauthenticated'
        elif seq > w.clock() + w.max_ahead_ns:
            why = 'ahead'            # whoever signed it, it cannot be accepted: unchecked
        elif seq <= w.last.get(sender, 0):
            # Nor can a seq at or below the sender's last accepted one (the window moves
            # only on verified messages, so this hides no real message): no verify for
            # replays of captured messages or forgeries with an old seq.
            why = 'replayed'
        elif not keyring.verify(public, tag, _signed_bytes(self.label, data, tag_at)):
            why = 'bad tag'          # a fresh seq that does not verify: a forgery
        else:
            why = w.check(sender, seq)
            if why is None:
                return None
        if count:
            self.count(why)
        return why

    def count(self, why: str) -> None:
        """Count one dropped message under ``why`` (a verdict of ``check``)."""
        attr = _COUNTER[why]
        setattr(self, attr, getattr(self, attr) + 1)

    def counts(self) -> dict[str, int]:
        p = self.prefix
        return {f'{p}_unauthenticated': self.unauthenticated, f'{p}_bad_tag': self.bad_tag,
                f'{p}_replayed': self.replayed, f'{p}_ahead': self.ahead}

    def rejected(self) -> int:
        return self.unauthenticated + self.bad_tag + self.replayed + self.ahead


COUNT_KEYS = tuple(Verifier({}, 0).counts())         # pbest_unauthenticated, ...


def status_verifier(ring: Keyring, robots, max_ahead: int,
                    clock: Callable[[], int] = time.time_ns) -> Verifier:
    """The verifier of these robots' status messages (their public keys from ``ring``)."""
    return Verifier({r: ring.public_key(r) for r in robots}, max_ahead, clock, STATUS, 'status')


def bridge_status_verifier(ring: Keyring, max_ahead: int,
                           clock: Callable[[], int] = time.time_ns) -> Verifier:
    """The verifier of the sim bridge's /bridge/status (its public key from ``ring``)."""
    return Verifier({BRIDGE: ring.public_key(BRIDGE)}, max_ahead, clock, BRIDGE_STATUS,
                    'bridge_status')
