"""Message authentication (swarm_pso_node/auth.py): per-process key files as the loaders
use them, Ed25519-signed /swarm/pbest and status with seq windows, wheel-command tags.
ROS-free: messages here are plain byte strings."""
from __future__ import annotations

import os

import pytest

from swarm_pso_node import auth, keyring

SKEW = auth.max_ahead_ns(30.0)


def _msg(body: bytes, tag_at: int = 8) -> bytes:
    """A stand-in serialised message: 8 bytes, 64 signature bytes at tag_at, the body."""
    return b'H' * tag_at + auth.NO_TAG + body


def _signed(signer: auth.Signer, body: bytes, tag_at: int = 8) -> bytes:
    data = bytearray(_msg(body, tag_at))
    data[tag_at:tag_at + auth.TAG_BYTES] = signer.tag(bytes(data), tag_at)
    return bytes(data)


@pytest.fixture(scope='module')
def rings():
    return keyring.generate(3)


def _verifier(rings, receiver='robot_0', **kw):
    pub = rings[receiver].public
    return auth.Verifier({r: pub[r] for r in keyring.robot_names(3) if r != receiver}, SKEW, **kw)


def test_load_own_takes_only_the_owners_file(tmp_path, rings):
    paths = keyring.write_all(tmp_path, rings)
    ring = auth.load_own(str(paths['robot_1']), 'robot_1')
    auth.need(ring, links=('robot_1',), public=('robot_0', 'robot_2'), signing=True)
    assert auth.load_own('', 'robot_1', auth_on=False) is None
    with pytest.raises(auth.KeysError, match='holds the keys of robot_0, not of robot_1'):
        auth.load_own(str(paths['robot_0']), 'robot_1')       # another learner's file
    with pytest.raises(auth.KeysError, match='no keys_file is given.*keys/robot_1.keys'):
        auth.load_own('', 'robot_1')
    with pytest.raises(auth.KeysError, match='no link key for robot_0'):
        auth.need(ring, links=('robot_0',))                    # a learner has only its own
    hw = auth.load_own(str(paths['bridge_robot_1']), 'bridge_robot_1')
    with pytest.raises(auth.KeysError, match='no signing key'):
        auth.need(hw, signing=True)
    os.chmod(paths['robot_2'], 0o640)
    with pytest.raises(auth.KeysError, match='readable by others'):
        auth.load_own(str(paths['robot_2']), 'robot_2')


def test_authentic_messages_pass_and_every_forgery_is_dropped_and_counted(rings):
    v = _verifier(rings)
    s1 = auth.Signer(rings['robot_1'].signing_key())
    good = _signed(s1, b'payload-1')
    seq = s1.next_seq()
    assert v.check('robot_1', seq, good, 8) is None
    assert v.check('robot_1', seq, good, 8) == 'replayed'              # the same again
    assert v.check('robot_1', seq - 5, good, 8) == 'replayed'          # an older one
    assert v.check('robot_1', s1.next_seq(), _msg(b'payload-1'), 8) == 'unauthenticated'
    tampered = good[:-1] + b'2'
    assert v.check('robot_1', s1.next_seq(), tampered, 8) == 'bad tag'
    # Signed with robot_2's key but claiming robot_1: wrongly signed.
    s2 = auth.Signer(rings['robot_2'].signing_key())
    assert v.check('robot_1', s1.next_seq(), _signed(s2, b'x'), 8) == 'bad tag'
    assert v.check('robot_7', 1, _signed(s2, b'x'), 8) == 'unauthenticated'   # no key
    assert v.check('robot_1', s1.next_seq(), good, -1) == 'unauthenticated'   # no layout
    assert v.counts() == {'pbest_unauthenticated': 3, 'pbest_bad_tag': 2, 'pbest_replayed': 2,
                          'pbest_ahead': 0}
    assert v.rejected() == 7
    # A real newer message still passes after all of that.
    assert v.check('robot_1', s1.next_seq(), _signed(s1, b'payload-2'), 8) is None


def test_a_learner_cannot_sign_as_another_robot(rings):
    """robot_1's file holds its own signing key and the others' PUBLIC keys only: whatever
    it signs verifies as robot_1 and never as robot_0 or robot_2."""
    insider = rings['robot_1']
    assert insider.signing is not None and set(insider.links) == {'robot_1'}
    assert all(insider.public[r] != insider.signing for r in insider.public)
    forger = auth.Signer(insider.signing_key())
    v = _verifier(rings, receiver='robot_2')
    forged = _signed(forger, b'I am robot_0')
    assert v.check('robot_0', forger.next_seq(), forged, 8) == 'bad tag'
    # A public key is no signing key: "signing" with it gives nothing that verifies.
    fake = auth.Signer(insider.public['robot_0'])
    assert v.check('robot_0', fake.next_seq(), _signed(fake, b'x'), 8) == 'bad tag'
    v1 = _verifier(rings, receiver='robot_0')
    assert v1.check('robot_1', forger.next_seq(), forged, 8) is None   # it speaks for itself


def test_a_far_ahead_seq_cannot_silence_a_sender(rings):
    now = [10**18]
    v = _verifier(rings, clock=lambda: now[0])
    s1 = auth.Signer(rings['robot_1'].signing_key())
    far = _signed(s1, b'forged future')
    assert v.check('robot_1', 2**63 - 1, far, 8) == 'ahead'            # even signed right
    assert v.check('robot_1', now[0] + SKEW + 1, far, 8) == 'ahead'
    assert v.counts()['pbest_ahead'] == 2
    # The window did not move: the real sender's next message (its clock) is accepted.
    assert v.check('robot_1', now[0], _signed(s1, b'real'), 8) is None
    assert v.check('robot_1', now[0] + SKEW, _signed(s1, b'skewed'), 8) is None  # within skew


def test_signatures_are_bound_to_their_kind(rings):
    """A status signature never verifies as /swarm/pbest (and back): labels differ."""
    key = rings['robot_1'].signing_key()
    status = _signed(auth.Signer(key, auth.STATUS), b'done')
    v = _verifier(rings)
    assert v.check('robot_1', 5, status, 8) == 'bad tag'
    sv = auth.status_verifier(rings['bridge'], keyring.robot_names(3), SKEW)
    assert sv.check('robot_1', 5, status, 8) is None
    assert sv.check('robot_1', 6, _signed(auth.Signer(key), b'done'), 8) == 'bad tag'
    assert set(sv.counts()) == {'status_unauthenticated', 'status_bad_tag',
                                'status_replayed', 'status_ahead'}


def test_the_signature_covers_the_bytes_on_both_sides_of_it(rings):
    s = auth.Signer(rings['robot_1'].signing_key())
    data = _signed(s, b'tail', tag_at=12)
    v = _verifier(rings)
    head_changed = b'X' + data[1:]
    assert v.check('robot_1', 1, head_changed, 12) == 'bad tag'
    assert v.check('robot_1', 2, data, 12) is None


def test_sequence_numbers_grow_across_signers_of_one_robot(rings):
    key = rings['robot_0'].signing_key()
    first = auth.Signer(key)
    seqs = [first.next_seq() for _ in range(100)]
    assert seqs == sorted(set(seqs))
    restarted = auth.Signer(key)        # a restarted learner: never taken for a replay
    assert restarted.next_seq() > seqs[-1]


def test_max_clock_skew_is_one_validated_experiment_key():
    from swarm_pso_node.learning import experiment
    from swarm_pso_node.learning.schema import PARAMETERS
    assert PARAMETERS['']['max_clock_skew_s'].default == 30.0
    assert experiment.load(None, ['max_clock_skew_s=2.5'])['max_clock_skew_s'] == 2.5
    for bad in ('0', '-1', 'abc'):
        with pytest.raises(ValueError, match='max_clock_skew_s'):
            experiment.load(None, [f'max_clock_skew_s={bad}'])
    assert auth.max_ahead_ns(2.5) == 2_500_000_000


def test_the_bridge_status_verifies_only_under_the_bridge_key(rings):
    """/bridge/status: a learner holds the bridge's public key; a signature by a robot's
    key, or one made for a learner status, does not verify; replays are dropped."""
    bridge = auth.Signer(rings['bridge'].signing_key(), auth.BRIDGE_STATUS)
    v = auth.bridge_status_verifier(rings['robot_0'], SKEW)
    assert 'bridge' in rings['robot_0'].public and rings['bridge'].signing is not None
    good = _signed(bridge, b'alive')
    assert v.check(auth.BRIDGE, 10, good, 8) is None
    assert v.check(auth.BRIDGE, 10, good, 8) == 'replayed'
    robot = auth.Signer(rings['robot_1'].signing_key(), auth.BRIDGE_STATUS)
    assert v.check(auth.BRIDGE, 11, _signed(robot, b'alive'), 8) == 'bad tag'
    learner_kind = auth.Signer(rings['bridge'].signing_key(), auth.STATUS)
    assert v.check(auth.BRIDGE, 12, _signed(learner_kind, b'alive'), 8) == 'bad tag'
    assert v.check(auth.BRIDGE, 13, _msg(b'alive'), 8) == 'unauthenticated'
    assert v.counts() == {'bridge_status_unauthenticated': 1, 'bridge_status_bad_tag': 2,
                          'bridge_status_replayed': 1, 'bridge_status_ahead': 0}


def test_an_old_seq_is_dropped_as_replayed_without_a_verify(rings, monkeypatch):
    """A seq at or below the sender's last accepted one cannot be accepted whoever signed
    it: dropped as replayed before the (costly) Ed25519 check, and the real sender's next
    message still passes."""
    v = _verifier(rings)
    s1 = auth.Signer(rings['robot_1'].signing_key())
    seq = s1.next_seq()
    assert v.check('robot_1', seq, _signed(s1, b'real'), 8) is None
    calls = []
    real_verify = keyring.verify
    monkeypatch.setattr(keyring, 'verify', lambda *a: calls.append(a) or real_verify(*a))
    forger = auth.Signer(rings['robot_2'].signing_key())
    for old in (seq, seq - 1, 1):
        assert v.check('robot_1', old, _signed(forger, b'forged'), 8) == 'replayed'
    assert calls == [] and v.replayed == 3
    assert v.check('robot_1', seq + 1, _signed(forger, b'forged'), 8) == 'bad tag'
    assert len(calls) == 1
    assert v.check('robot_1', s1.next_seq(), _signed(s1, b'next'), 8) is None
