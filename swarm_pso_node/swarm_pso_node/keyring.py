"""The key material of a run: one file per process, holding only what that process needs
(ROS-free; the nodes only load their file and call these functions).

Kinds of key (docs/security.md, threat model):

* ``link <robot>``: 32-byte HMAC key shared by robot k's learner and the bridge that
  drives robot k (the sim bridge, or robot k's hardware bridge). It authenticates robot
  k's wheel commands and sensor readings; no other learner holds it.
* ``track <robot>``: 32-byte HMAC key shared by robot k's learner and whoever publishes
  the tracked poses (the sim bridge, or the tracker of a hardware arena). A poses message
  carries one tag per robot, so the tracker needs no link key.
* ``sign``: the owner's Ed25519 private key (raw 32 bytes). Robots sign their
  ``/swarm/pbest`` messages and their status with it, the bridge its status.
* ``public <name>``: Ed25519 public keys (raw 32 bytes) of the robots and the bridge.
  Holding another robot's public key lets a learner check that robot's messages, never
  speak for it.
* ``operator``: 32-byte HMAC key of the control services (pause, reset, ...), held by the
  operator's tools (launcher, recorder, CLI) and the bridges that serve them.

Owners (``owners(robots)``): ``robot_<k>`` (a learner), ``bridge`` (the sim bridge, also
the tracker of the simulated arena), ``bridge_robot_<k>`` (robot k's hardware bridge),
``tracker`` (the pose source of a hardware arena) and ``operator``.

File format (``<run>/keys/<owner>.keys``, mode 0600, refused when readable by others):
a line ``owner <name>`` first, then one line per key: ``<kind> [<name>] <64 hex digits>``;
``#`` starts a comment.
"""
from __future__ import annotations

import hashlib
import hmac
import re
import secrets
import stat
import struct
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Mapping, Optional

from .learning import atomic

KEY_BYTES = 32
SIGNATURE_BYTES = 64
SESSION_BYTES = 16
KEYS_DIR = 'keys'
SUFFIX = '.keys'

_ROBOT = re.compile(r'robot_(\d+)')
_NAMED = ('link', 'track', 'public')
_HEX = re.compile(r'[0-9a-fA-F]{%d}' % (2 * KEY_BYTES))
_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*')


class KeysError(ValueError):
    """An unusable key file or a key a process does not hold (one line, names the file)."""


@dataclass(frozen=True)
class Keyring:
    """What one process holds. ``source`` names the file it came from (for errors)."""
    owner: str
    links: Mapping[str, bytes] = field(default_factory=dict)
    tracks: Mapping[str, bytes] = field(default_factory=dict)
    signing: Optional[bytes] = None
    public: Mapping[str, bytes] = field(default_factory=dict)
    operator: Optional[bytes] = None
    source: str = ''

    def _need(self, table: Mapping[str, bytes], kind: str, name: str) -> bytes:
        key = table.get(name)
        if key is None:
            raise KeysError(f'{self._where()}: no {kind} key for {name}')
        return key

    def _where(self) -> str:
        return f'key file {self.source}' if self.source else f'keys of {self.owner}'

    def link(self, robot: str) -> bytes:
        return self._need(self.links, 'link', robot)

    def track(self, robot: str) -> bytes:
        return self._need(self.tracks, 'track', robot)

    def public_key(self, name: str) -> bytes:
        return self._need(self.public, 'public', name)

    def signing_key(self) -> bytes:
        if self.signing is None:
            raise KeysError(f'{self._where()}: no signing key')
        return self.signing

    def operator_key(self) -> bytes:
        if self.operator is None:
            raise KeysError(f'{self._where()}: no operator key')
        return self.operator


# ------------------------------------------------------------------ generation
def robot_names(robots: int) -> list[str]:
    return [f'robot_{k}' for k in range(robots)]


def owners(robots: int) -> list[str]:
    """Every process that gets a key file, in a fixed order."""
    names = robot_names(robots)
    return names + ['bridge'] + [f'bridge_{r}' for r in names] + ['tracker', 'operator']


def _ed25519_pair() -> tuple[bytes, bytes]:
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
    private = Ed25519PrivateKey.generate()
    raw = serialization.Encoding.Raw
    return (private.private_bytes(raw, serialization.PrivateFormat.Raw,
                                  serialization.NoEncryption()),
            private.public_key().public_bytes(raw, serialization.PublicFormat.Raw))


def generate(robots: int) -> dict[str, Keyring]:
    """Fresh keys of a run of ``robots`` robots: one Keyring per owner (``owners``)."""
    names = robot_names(robots)
    links = {r: secrets.token_bytes(KEY_BYTES) for r in names}
    tracks = {r: secrets.token_bytes(KEY_BYTES) for r in names}
    pairs = {n: _ed25519_pair() for n in names + ['bridge']}
    public = {n: pub for n, (_, pub) in pairs.items()}
    operator = secrets.token_bytes(KEY_BYTES)
    rings = {r: Keyring(r, links={r: links[r]}, tracks={r: tracks[r]}, signing=pairs[r][0],
                        public=public) for r in names}
    rings['bridge'] = Keyring('bridge', links=links, tracks=tracks, signing=pairs['bridge'][0],
                              public={r: public[r] for r in names}, operator=operator)
    for r in names:
        # A robot's hardware bridge checks only its own learner (commands, status).
        rings[f'bridge_{r}'] = Keyring(f'bridge_{r}', links={r: links[r]},
                                       public={r: public[r]}, operator=operator)
    rings['tracker'] = Keyring('tracker', tracks=tracks)
    rings['operator'] = Keyring('operator', public={'bridge': public['bridge']},
                                operator=operator)
    return rings


# ------------------------------------------------------------------ files
def keys_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / KEYS_DIR


def path_for(run_dir: str | Path, owner: str) -> Path:
    return keys_dir(run_dir) / f'{owner}{SUFFIX}'


def _robot_order(name: str) -> tuple[int, str]:
    m = _ROBOT.fullmatch(name)
    return (int(m.group(1)), '') if m else (1 << 30, name)


def dumps(ring: Keyring) -> str:
    lines = [f'# swarm-learning keys of {ring.owner}: keep secret (mode 0600).',
             f'owner {ring.owner}']
    for kind, table in (('link', ring.links), ('track', ring.tracks), ('public', ring.public)):
        lines += [f'{kind} {name} {key.hex()}'
                  for name, key in sorted(table.items(), key=lambda kv: _robot_order(kv[0]))]
    if ring.signing is not None:
        lines.append(f'sign {ring.signing.hex()}')
    if ring.operator is not None:
        lines.append(f'operator {ring.operator.hex()}')
    return '\n'.join(lines) + '\n'


def write(path: str | Path, ring: Keyring) -> Path:
    """Write ``ring`` with mode 0600 from the start (never readable by others, not even
    briefly), replacing any file there atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    atomic.write_text(path, dumps(ring), mode=0o600)
    return path


def write_all(run_dir: str | Path, rings: Mapping[str, Keyring]) -> dict[str, Path]:
    """One file per owner under ``<run_dir>/keys/``; returns owner -> path."""
    return {owner: write(path_for(run_dir, owner), ring) for owner, ring in rings.items()}


def loads(text: str, source: str = '') -> Keyring:
    where = f'key file {source}' if source else 'keys'
    owner = None
    tables: dict[str, dict[str, bytes]] = {k: {} for k in _NAMED}
    single: dict[str, bytes] = {}
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        words = line.split()
        kind = words[0]
        name = words[1] if len(words) == 3 or kind == 'owner' else None
        key = words[-1] if len(words) >= 2 and kind != 'owner' else None
        if len(words) > 3 or (key is not None and not _HEX.fullmatch(key)) or (
                name is not None and not _NAME.fullmatch(name)):
            kind = None
        if kind == 'owner' and name and len(words) == 2 and owner is None:
            owner = name
        elif kind in _NAMED and name and key:
            tables[kind][name] = bytes.fromhex(key)
        elif kind in ('sign', 'operator') and not name and key and kind not in single:
            single[kind] = bytes.fromhex(key)
        else:
            raise KeysError(f'{where}, line {n}: expected "owner <name>", "<link|track|public>'
                            f' <name> <{2 * KEY_BYTES} hex>" or "<sign|operator> '
                            f'<{2 * KEY_BYTES} hex>", once each')
    if owner is None:
        raise KeysError(f'{where}: no "owner <name>" line')
    return Keyring(owner, links=tables['link'], tracks=tables['track'],
                   signing=single.get('sign'), public=tables['public'],
                   operator=single.get('operator'), source=source)


def load(path: str | Path, owner: Optional[str] = None) -> Keyring:
    """The keys in ``path``; KeysError if it is unreadable, malformed, readable by group
    or others, or (``owner`` given) another process's file."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text()
    except OSError as exc:
        raise KeysError(f'key file {path}: {exc.strerror or exc}') from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeysError(f'key file {path}: readable by others (mode {stat.S_IMODE(mode):o}); '
                        f'chmod 600 {path}')
    ring = loads(text, str(path))
    if owner is not None and ring.owner != owner:
        raise KeysError(f'key file {path}: holds the keys of {ring.owner}, not of {owner}')
    return ring


# ------------------------------------------------------------------ primitives
def mac(key: bytes, label: bytes, *parts: bytes) -> bytes:
    """HMAC-SHA256 of ``parts`` under ``key``, domain-separated by ``label`` (b'cmd',
    b'reading', ...: a tag made for one kind of message never verifies as another), each
    part length-prefixed so no two part lists give the same bytes."""
    h = hmac.new(key, label + b'\x00', hashlib.sha256)
    for p in parts:
        h.update(struct.pack('<I', len(p)))
        h.update(p)
    return h.digest()


def mac_ok(key: bytes, tag: bytes, label: bytes, *parts: bytes) -> bool:
    """True if ``tag`` (the full tag, or its first 16 bytes or more) is ``mac`` of these."""
    tag = bytes(tag)
    return len(tag) >= 16 and hmac.compare_digest(tag, mac(key, label, *parts)[:len(tag)])


@lru_cache(maxsize=64)
def _private(raw: bytes):
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
    return Ed25519PrivateKey.from_private_bytes(raw)


@lru_cache(maxsize=1024)
def _public(raw: bytes):
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey
    return Ed25519PublicKey.from_public_bytes(raw)


def sign(private: bytes, data: bytes) -> bytes:
    """Ed25519 signature (64 bytes) of ``data``."""
    return _private(bytes(private)).sign(bytes(data))


def verify(public: bytes, signature: bytes, data: bytes) -> bool:
    from cryptography.exceptions import InvalidSignature
    if len(signature) != SIGNATURE_BYTES:
        return False
    try:
        _public(bytes(public)).verify(bytes(signature), bytes(data))
        return True
    except (InvalidSignature, ValueError):
        return False


# ------------------------------------------------------------------ sessions
def new_session(now_ns: Optional[int] = None) -> bytes:
    """A bridge session id: its start time (8 bytes, ns, big-endian, so later sessions
    compare greater) and 8 random bytes. A receiver accepts a new session only when it is
    later than the one it knows, so a recorded old session never verifies as current."""
    t = time.time_ns() if now_ns is None else now_ns
    return struct.pack('>Q', t) + secrets.token_bytes(SESSION_BYTES - 8)


def session_start_ns(session: bytes) -> int:
    if len(session) != SESSION_BYTES:
        raise ValueError(f'a session id has {SESSION_BYTES} bytes, not {len(session)}')
    return struct.unpack('>Q', bytes(session[:8]))[0]


class SeqWindow:
    """Replay window of one receiver: per sender, a seq (ns of the sender's wall clock)
    must be above the last accepted one and at most ``max_ahead_ns`` ahead of the
    receiver's clock. A seq too far ahead is rejected WITHOUT advancing the window, so a
    forged seq near 2**63 cannot silence the real sender."""

    def __init__(self, max_ahead_ns: int, clock=time.time_ns) -> None:
        self.max_ahead_ns = int(max_ahead_ns)
        self.clock = clock
        self.last: dict[str, int] = {}

    def check(self, sender: str, seq: int) -> Optional[str]:
        """None if new and plausible (then remembered); else 'replayed' or 'ahead'."""
        if seq <= self.last.get(sender, 0):
            return 'replayed'
        if seq > self.clock() + self.max_ahead_ns:
            return 'ahead'
        self.last[sender] = seq
        return None
