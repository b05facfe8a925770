"""Control requests (swarm_pso_node/control.py): only the operator's fresh, signed
requests pass; every refusal has a reason and is counted."""
from __future__ import annotations

import pytest

from swarm_pso_node import control, keyring

KEY = bytes(range(32))
PAUSE, RESET = '/bridge/pause', '/bridge/reset'
SKEW = 30 * 10**9


class Clock:
    def __init__(self, t: int) -> None:
        self.t = t

    def __call__(self) -> int:
        return self.t


def gate(clock: Clock) -> control.Gate:
    return control.Gate(KEY, SKEW, clock)


def test_signed_requests_pass_and_seqs_increase_within_one_tick() -> None:
    clock = Clock(10**18)
    g = gate(clock)
    clock.t += 1000
    signer = control.Signer(KEY, clock)         # the same ns for every request
    seqs = []
    for data in (True, False, True):
        seq, auth = signer.sign(PAUSE, control.pause_fields(data))
        assert g.check(PAUSE, control.pause_fields(data), seq, auth) is None
        seqs.append(seq)
    assert seqs == sorted(set(seqs)) and g.accepted == 3 and g.refused_total == 0


@pytest.mark.parametrize('tamper, reason', [
    ('other_key', 'unauthenticated'),
    ('zero_tag', 'unauthenticated'),
    ('short_tag', 'unauthenticated'),
    ('other_service', 'unauthenticated'),     # a pause's tag is no reset's
    ('flipped_data', 'unauthenticated'),      # a signed resume does not pause
    ('other_seq', 'unauthenticated'),
    ('replay', 'replayed'),
    ('ahead', 'ahead'),
    ('before_start', 'before_start'),         # recorded in an earlier bridge session
])
def test_refused_with_a_reason_and_counted(tamper: str, reason: str) -> None:
    clock = Clock(10**18)
    g = gate(clock)
    clock.t += 5 * 10**9
    service, fields = PAUSE, control.pause_fields(True)
    seq = clock.t
    key = b'\x07' * 32 if tamper == 'other_key' else KEY
    if tamper == 'ahead':
        seq = clock.t + SKEW + 1
    if tamper == 'before_start':
        seq = g.start_ns - 1
    auth = control.tag(key, service, fields, seq)
    if tamper == 'replay':
        assert g.check(service, fields, seq, auth) is None
    elif tamper == 'zero_tag':
        auth = bytes(32)
    elif tamper == 'short_tag':
        auth = auth[:16]
    elif tamper == 'other_service':
        service = RESET
        fields = control.reset_fields()
    elif tamper == 'flipped_data':
        fields = control.pause_fields(False)
    elif tamper == 'other_seq':
        seq += 1
    assert g.check(service, fields, seq, auth) == reason
    assert g.refused == {reason: 1} and g.refused_total == 1
    assert control.reason_text(reason) != reason          # a sentence for the caller


def test_without_a_key_the_gate_is_closed() -> None:
    clock = Clock(10**18)
    g = control.Gate(None, SKEW, clock)
    clock.t += 10**9
    seq, auth = control.Signer(KEY, clock).sign(PAUSE, b'\x01')
    assert g.check(PAUSE, b'\x01', seq, auth) == 'no_key' and g.refused_total == 1


def test_a_forged_far_seq_does_not_silence_the_operator() -> None:
    clock = Clock(10**18)
    g = gate(clock)
    clock.t += 10**9
    far = 2**63
    assert g.check(PAUSE, b'\x01', far, control.tag(b'\x09' * 32, PAUSE, b'\x01', far)) \
        == 'unauthenticated'
    seq, auth = control.Signer(KEY, clock).sign(PAUSE, b'\x01')
    assert g.check(PAUSE, b'\x01', seq, auth) is None


def test_operator_key_from_the_operator_and_the_bridge_files(tmp_path) -> None:
    rings = keyring.generate(2)
    paths = keyring.write_all(tmp_path, rings)
    assert control.load_operator_key(paths['operator']) == rings['operator'].operator
    assert control.load_operator_key(paths['bridge']) == rings['operator'].operator
    with pytest.raises(keyring.KeysError, match='no operator key'):
        control.load_operator_key(paths['robot_0'])        # a learner cannot control
    with pytest.raises(keyring.KeysError, match='key file'):
        control.load_operator_key(tmp_path / 'missing.keys')
