"""Session-bound links (swarm_pso_node/links.py): readings, commands, poses, departures."""
from __future__ import annotations

import numpy as np

from swarm_pso_node import keyring, links

KEY = b'\x11' * 32
OTHER = b'\x22' * 32
STAMP = b'\x01\x00\x00\x00\x00\xe1\xf5\x05'


def _reading(session: bytes, step: int, key: bytes = KEY) -> tuple[bytes, bytes]:
    values, true = np.linspace(0, 1, 8), np.linspace(1, 0, 8)
    auth = links.reading_auth(key, session, 'robot_1', STAMP, step, values, true)
    return auth, links.reading_auth(KEY, session, 'robot_1', STAMP, step, values, true)


def test_a_reading_is_used_only_if_it_verifies_and_its_step_does_not_go_back() -> None:
    s1 = keyring.new_session(now_ns=1_000)
    gate = links.ReadingGate(KEY)
    assert gate.check(s1, *_reading(s1, 5), 5) == gate.OK
    # An outsider's reading (any key but the link key), step 0 or one step ahead:
    # dropped and counted, the gate's state does not move.
    for step in (0, 6):
        forged, expected = _reading(s1, step, OTHER)
        assert gate.check(s1, forged, expected, step) == gate.UNAUTHENTICATED
    assert gate.unauthenticated == 2 and gate.top_step == 5 and gate.session == s1
    assert gate.check(s1, *_reading(s1, 5), 5) == gate.OK          # a re-sent reading
    assert gate.check(s1, *_reading(s1, 4), 4) == gate.REPLAYED    # an older step
    assert gate.replayed == 1 and gate.top_step == 5
    # Only a verified LATER session is a restarted bridge; an earlier one is a replay.
    s0 = keyring.new_session(now_ns=500)
    assert gate.check(s0, *_reading(s0, 9), 9) == gate.REPLAYED
    s2 = keyring.new_session(now_ns=2_000)
    assert gate.check(s2, *_reading(s2, 0), 0) == gate.RESTARTED
    forged, expected = _reading(s2, 0, OTHER)
    assert gate.check(s2, forged, expected, 0) == gate.UNAUTHENTICATED
    assert gate.session == s1


def test_the_cheap_session_check_skips_the_mac_of_old_or_malformed_sessions() -> None:
    gate = links.ReadingGate(KEY)
    s1 = keyring.new_session(now_ns=1_000)
    assert gate.plausible_session(s1)                       # nothing known yet
    gate.check(s1, *_reading(s1, 0), 0)
    assert gate.plausible_session(s1)
    assert not gate.plausible_session(keyring.new_session(now_ns=999))
    assert not gate.plausible_session(s1[:8])
    assert gate.plausible_session(keyring.new_session(now_ns=1_001))


def test_command_tags_bind_session_stamp_twist_and_key() -> None:
    s1, s2 = keyring.new_session(), keyring.new_session()
    tag = links.command_tag(KEY, s1, STAMP, 0.1, -0.5)
    frame = f'robot_1/base_link#{tag}'
    assert links.command_ok(KEY, s1, frame, STAMP, 0.1, -0.5)
    assert links.command_ok(KEY, s1, frame.encode(), STAMP, 0.1, -0.5)
    assert not links.command_ok(KEY, s2, frame, STAMP, 0.1, -0.5)       # another session
    assert not links.command_ok(OTHER, s1, frame, STAMP, 0.1, -0.5)     # another key
    assert not links.command_ok(KEY, s1, frame, STAMP, 0.1, 0.5)        # another twist
    assert not links.command_ok(KEY, s1, frame, b'\x02' + STAMP[1:], 0.1, -0.5)
    assert not links.command_ok(KEY, s1, frame[:-1], STAMP, 0.1, -0.5)
    assert not links.command_ok(KEY, s1, 'robot_1/base_link', STAMP, 0.1, -0.5)
    # A reading's MAC is not a command's (domain separation).
    assert links.command_tag(KEY, s1, STAMP, 0.0, 0.0) != links.command_tag(KEY, s2, STAMP,
                                                                            0.0, 0.0)


def test_each_robot_checks_only_its_own_pose_tag() -> None:
    session = keyring.new_session()
    names = ['robot_0', 'robot_1']
    poses = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    data = links.poses_bytes(STAMP, names, poses)
    tags = links.poses_tags([KEY, OTHER], session, data)
    assert len(tags) == 2 * links.POSE_TAG_BYTES
    assert links.pose_tag_ok(KEY, 0, session, tags, data)
    assert links.pose_tag_ok(OTHER, 1, session, tags, data)
    assert not links.pose_tag_ok(KEY, 1, session, tags, data)
    moved = links.poses_bytes(STAMP, names, poses + [[0.01, 0, 0], [0, 0, 0]])
    assert not links.pose_tag_ok(KEY, 0, session, tags, moved)
    assert not links.pose_tag_ok(KEY, 0, keyring.new_session(), tags, data)
    assert not links.pose_tag_ok(KEY, 0, session, b'', data)            # untagged


def test_an_outside_publisher_does_not_hide_a_departure() -> None:
    watch = links.PublisherWatch()
    assert not watch.look([b'learner'])          # no authenticated command yet: unknown
    watch.authenticated()
    assert not watch.look([b'learner'])          # the learner's publisher is a candidate
    assert not watch.look([b'learner', b'outsider'])
    watch.authenticated()
    assert not watch.look([b'learner', b'outsider'])
    assert watch.look([b'outsider'])             # the learner left: the outsider stays
    assert not watch.look([b'outsider'])         # reported once
    watch.authenticated()                        # a restarted learner
    assert not watch.look([b'outsider', b'learner2'])
    assert watch.look([b'outsider'])


def test_link_keys_come_from_keys_txt_or_a_key_file() -> None:
    assert links.link_key({'robot_1': KEY}, 'robot_1') == KEY
    rings = keyring.generate(2)
    assert links.link_key(rings['robot_1'], 'robot_1') == rings['bridge'].link('robot_1')
    assert links.track_key(rings['robot_1'], 'robot_1') == rings['tracker'].track('robot_1')


def test_the_cached_macs_are_keyrings() -> None:
    session = keyring.new_session()
    values = np.linspace(0, 1, 3)
    assert links.reading_auth(KEY, session, 'robot_1', STAMP, 4, values, values) == \
        keyring.mac(KEY, b'reading', session, b'robot_1', STAMP, (4).to_bytes(8, 'little'),
                    values.astype('<f8').tobytes(), values.astype('<f8').tobytes())
    assert links.command_tag(KEY, session, STAMP, 0.5, -0.25) == keyring.mac(
        KEY, b'cmd', session, STAMP, np.array([0.5, -0.25]).astype('<f8').tobytes())[:16].hex()
    data = links.poses_bytes(STAMP, ['robot_0'], [[0.0, 1.0, 2.0]])
    assert links.poses_tags([KEY], session, data) == keyring.mac(KEY, b'poses', session,
                                                                 data)[:16]
