"""keyring: each process's file holds only what it needs; the primitives and windows."""
import os
import stat

import pytest

from swarm_pso_node import keyring as kr


def test_each_owner_holds_only_its_keys():
    rings = kr.generate(3)
    assert list(rings) == kr.owners(3)
    r1 = rings['robot_1']
    assert set(r1.links) == {'robot_1'} and set(r1.tracks) == {'robot_1'}
    assert set(r1.public) == {'robot_0', 'robot_1', 'robot_2', 'bridge'}
    assert r1.signing is not None and r1.operator is None
    # No learner holds another robot's link or signing key.
    for k in (0, 2):
        assert rings[f'robot_{k}'].links['robot_' + str(k)] != r1.links['robot_1']
        assert rings[f'robot_{k}'].signing != r1.signing
    b = rings['bridge']
    assert set(b.links) == {'robot_0', 'robot_1', 'robot_2'} and b.operator is not None
    assert b.links['robot_1'] == r1.links['robot_1']
    hw = rings['bridge_robot_1']
    assert set(hw.links) == {'robot_1'} and hw.signing is None and set(hw.public) == {'robot_1'}
    assert set(rings['tracker'].tracks) == {'robot_0', 'robot_1', 'robot_2'}
    assert not rings['tracker'].links and rings['tracker'].operator is None
    op = rings['operator']
    assert op.operator == b.operator and not op.links and op.signing is None
    with pytest.raises(kr.KeysError, match='no link key for robot_0'):
        r1.link('robot_0')


def test_files_roundtrip_0600_and_refusals(tmp_path):
    rings = kr.generate(2)
    paths = kr.write_all(tmp_path, rings)
    for owner, path in paths.items():
        assert path == kr.path_for(tmp_path, owner)
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
        back = kr.load(path, owner)
        assert back == kr.Keyring(**{**rings[owner].__dict__, 'source': str(path)})
    with pytest.raises(kr.KeysError, match='holds the keys of robot_0, not of robot_1'):
        kr.load(paths['robot_0'], 'robot_1')
    os.chmod(paths['robot_0'], 0o644)
    with pytest.raises(kr.KeysError, match='readable by others'):
        kr.load(paths['robot_0'])
    bad = tmp_path / 'bad.keys'
    bad.write_text('owner robot_0\nlink robot_0 abcd\n')
    bad.chmod(0o600)
    with pytest.raises(kr.KeysError, match='line 2'):
        kr.load(bad)
    with pytest.raises(kr.KeysError, match='No such file'):
        kr.load(tmp_path / 'missing.keys')


def test_mac_is_domain_separated_and_unambiguous():
    key = bytes(32)
    t = kr.mac(key, b'cmd', b'ab', b'c')
    assert kr.mac_ok(key, t, b'cmd', b'ab', b'c') and kr.mac_ok(key, t[:16], b'cmd', b'ab', b'c')
    assert not kr.mac_ok(key, t, b'reading', b'ab', b'c')
    assert not kr.mac_ok(key, t, b'cmd', b'a', b'bc')
    assert not kr.mac_ok(key, t[:8], b'cmd', b'ab', b'c')      # too short to mean anything


def test_ed25519_sign_verify():
    rings = kr.generate(2)
    sig = kr.sign(rings['robot_0'].signing, b'data')
    assert len(sig) == kr.SIGNATURE_BYTES
    pub = rings['robot_1'].public_key('robot_0')
    assert kr.verify(pub, sig, b'data')
    assert not kr.verify(pub, sig, b'datA')
    assert not kr.verify(rings['robot_0'].public_key('robot_1'), sig, b'data')
    assert not kr.verify(pub, sig[:-1], b'data')


def test_sessions_order_by_start():
    a, b = kr.new_session(10), kr.new_session(11)
    assert len(a) == kr.SESSION_BYTES and kr.session_start_ns(a) == 10
    assert kr.session_start_ns(b) > kr.session_start_ns(a)
    with pytest.raises(ValueError):
        kr.session_start_ns(b'short')


def test_seq_window_rejects_far_ahead_without_advancing():
    now = [1_000_000]
    w = kr.SeqWindow(max_ahead_ns=500, clock=lambda: now[0])
    assert w.check('robot_1', 999_000) is None
    assert w.check('robot_1', 999_000) == 'replayed'
    assert w.check('robot_1', 2 ** 63 - 1) == 'ahead'
    assert w.check('robot_1', 999_001) is None        # the real sender is not silenced
    assert w.check('robot_1', 1_000_500) is None      # within the skew
    assert w.check('robot_2', 1_000_501) == 'ahead'
