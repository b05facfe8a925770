"""The learner's /swarm/pbest intake (swarm_pso_node/intake.py), without ROS.

Messages here are a stand-in layout (a JSON header, then seq and tag as in the real
CDR) read by an injected header parser, so every rule is tested on bytes alone; the
node tests (tests/node/test_learner_node.py) run the same class on real messages.
"""
from __future__ import annotations

import json
import struct
import time

import pytest

from swarm_pso_node import auth, keyring
from swarm_pso_node.intake import CATCH_UP_STEPS, FLOOD_PER_STEP, Intake
from swarm_pso_node.ros.cdr import CdrError

RINGS = keyring.generate(3)
KEYS = {r: RINGS[r].signing_key() for r in keyring.robot_names(3)}     # signing keys


def verifier_of_robot_0() -> auth.Verifier:
    """What robot_0 holds: the others' public keys."""
    pub = RINGS['robot_0'].public
    return auth.Verifier({r: pub[r] for r in ('robot_1', 'robot_2')}, auth.max_ahead_ns(30))


def msg(idx: int, iteration: int = 0, rnd: int = 0, final: bool = False, epoch: int = 0,
        robot: str | None = None, seq: int = 0, key: bytes | None = None,
        body: str = '') -> bytes:
    head = json.dumps({'robot': robot or f'robot_{idx}', 'idx': idx, 'epoch': epoch,
                       'it': iteration, 'rnd': rnd, 'final': final, 'body': body}).encode()
    data = head + struct.pack('<Q', seq) + auth.NO_TAG
    if key is not None:
        tag_at = len(data) - auth.TAG_BYTES
        data = data[:tag_at] + auth.Signer(key).tag(data, tag_at)
    return data


class Parser:
    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, data: bytes) -> tuple:
        self.calls += 1
        tag_at = len(data) - auth.TAG_BYTES
        try:
            h = json.loads(data[:tag_at - 8])
        except ValueError:
            raise CdrError('malformed') from None
        seq, = struct.unpack('<Q', data[tag_at - 8:tag_at])
        return h['robot'], h['idx'], h['epoch'], h['it'], h['rnd'], h['final'], seq, tag_at


def intake(verifier: auth.Verifier | None = None, **kw) -> tuple[Intake, Parser]:
    parser = Parser()
    return Intake(0, 3, parser, verifier, **kw), parser


def test_the_newest_message_of_each_sender_waits_for_the_step():
    it, _ = intake()
    older, newer, other = msg(1, iteration=0), msg(1, iteration=1), msg(2, iteration=0)
    for data in (newer, older, other):           # an older one after a newer: dropped
        it.hot(data)
    taken, floods = it.step()
    assert sorted(taken) == sorted([newer, other]) and floods == []
    assert it.superseded == 1
    assert it.step() == ([], [])                  # taken once


def test_own_echoes_are_ignored_and_others_in_our_name_counted():
    it, _ = intake()
    mine = msg(0, iteration=3)
    it.sent(mine)
    it.hot(mine)
    it.hot(msg(0, iteration=4))                   # someone else speaking as robot_0
    it.hot(msg(2, robot='robot_0'))               # robot_0's name, another index
    assert it.step() == ([], [])
    assert it.own_name_rejected == 2 and it.was_sent(mine)


def test_malformed_and_impossible_senders_are_counted_and_repeats_not_parsed():
    it, parser = intake()
    bad = b'not a header' + bytes(8 + auth.TAG_BYTES)
    for data in (bad, msg(7), msg(1, robot='robot_2')):
        it.hot(data)
    assert it.rejected == 3
    calls = parser.calls
    for _ in range(5):
        it.hot(bad)                              # the same bytes: the remembered verdict
    assert parser.calls == calls and it.rejected == 8
    assert it.step() == ([], [])


def test_a_flood_is_reported_once_and_counted_per_step():
    it, _ = intake()
    for k in range(FLOOD_PER_STEP + 5):
        it.hot(msg(1, iteration=k))
    taken, floods = it.step()
    assert taken == [msg(1, iteration=FLOOD_PER_STEP + 4)]
    assert floods == [('robot_1', FLOOD_PER_STEP + 5)]
    for k in range(FLOOD_PER_STEP + 5):
        it.hot(msg(1, iteration=100 + k))
    assert it.step()[1] == []                     # known already
    for k in range(FLOOD_PER_STEP):
        it.hot(msg(2, iteration=k))               # at the limit: no flood
    assert it.step()[1] == []
    assert it.counts()['flood_senders'] == ['robot_1']


def test_authentication_drops_forgeries_before_they_displace_anything():
    verifier = verifier_of_robot_0()
    it, parser = intake(verifier)
    good = msg(1, iteration=0, seq=10, key=KEYS['robot_1'])
    forged = msg(1, iteration=5, seq=11, key=KEYS['robot_2'])   # newer, wrong key
    unsigned = msg(1, iteration=6, seq=12)
    replay = msg(1, iteration=0, seq=10, key=KEYS['robot_1'], body='again')
    for data in (good, forged, unsigned, replay, forged):
        it.hot(data)
    assert it.step()[0] == [good]
    c = it.counts()
    assert (c['pbest_bad_tag'], c['pbest_unauthenticated'], c['pbest_replayed']) == (2, 1, 1)
    assert parser.calls == 4                      # the second forged copy: from memory


def test_an_insider_far_ahead_cannot_silence_the_others():
    """robot_1 (an insider with its own key file) signs as robot_2, and as itself, with a
    seq near 2**63: dropped and counted, and robot_2's real messages are still taken."""
    it, _ = intake(verifier_of_robot_0())
    as_2 = msg(2, iteration=9, seq=2**63 - 5, key=KEYS['robot_1'])
    own_far = msg(1, iteration=9, seq=2**63 - 5, key=KEYS['robot_1'])
    as_2_now = msg(2, iteration=9, seq=time.time_ns(), key=KEYS['robot_1'])
    for data in (as_2, own_far, as_2_now):
        it.hot(data)
    assert it.step()[0] == []
    c = it.counts()
    assert (c['pbest_ahead'], c['pbest_bad_tag']) == (2, 1), c
    real = msg(2, iteration=1, seq=time.time_ns(), key=KEYS['robot_2'])
    it.hot(real)
    assert it.step()[0] == [real]


def test_twins_of_the_two_readers_count_once():
    it, _ = intake()
    it.opened(now_ns=1000)
    a, b = msg(1, iteration=1), msg(2, iteration=1)
    it.hot(a)
    it.catch_up(a, source_timestamp_ns=2000)      # its twin
    it.catch_up(b, source_timestamp_ns=2000)      # the catch-up copy first
    it.hot(b)
    assert sorted(it.step()[0]) == sorted([a, b]) and it.superseded == 0
    # History (sent before the reader was opened): used if new, never counted.
    old = msg(1, iteration=0)
    it.catch_up(old, source_timestamp_ns=500)
    it.catch_up(old, source_timestamp_ns=500)
    assert it.superseded == 0 and it.step()[0] == [old]
    it.closed()
    assert not it.catch_up_open and it.catch_ups == 1


def test_behind_until_a_first_wait_is_over_and_again_when_a_wait_runs_long():
    it, _ = intake()
    assert it.behind(0, 'evaluating', 0)
    assert not it.behind(1, 'waiting', 0) and it.joined
    assert not it.behind(1, 'waiting', CATCH_UP_STEPS - 1)
    assert it.behind(1, 'waiting', CATCH_UP_STEPS)
    deployed, _ = intake(joined=True)               # nothing to share: never behind
    assert not deployed.behind(0, 'deploy', 0)


@pytest.mark.parametrize('final', [False, True])
def test_a_final_word_outranks_the_same_round(final):
    it, _ = intake()
    it.hot(msg(1, iteration=2, final=final))
    it.hot(msg(1, iteration=2, final=not final))
    assert it.step()[0] == [msg(1, iteration=2, final=True)]
