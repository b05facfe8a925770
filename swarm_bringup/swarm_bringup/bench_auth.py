"""Benchmark row ``auth``: the cost of authentication per message (swarm_pso_node/auth.py).

    python -m swarm_bringup.bench_auth [--quick] [--json FILE] [--particles 6]

Per message kind, microseconds of CPU per message in this process, what the learner and
the bridge do on their hot paths:

* ``pbest_sign``: ``cdr.sign_pbest`` of a serialised /swarm/pbest message (next seq,
  Ed25519 signature, patch), for a message of ``--particles`` personal bests of the Table
  II dimension (24);
* ``pbest_verify``: ``cdr.parse_pbest_header`` + ``auth.Verifier.check`` of such a
  message with the sender's public key (what intake does before anything else);
* ``pbest_reject_unsigned``: the same for an unsigned message (a flood without keys),
  ``pbest_reject_ahead``: for one with a seq near 2**63 (dropped before the signature);
  ``pbest_reject_replayed``: for captured authentic messages replayed (seq not above the
  last accepted one: dropped before the signature too);
* ``pbest_hmac_sign`` / ``pbest_hmac_verify``: HMAC-SHA256 of the same bytes, what the
  first round's shared-key tags cost (for the comparison, in the same process);
* ``status_sign`` / ``status_verify``: serialising + ``cdr.sign_status`` of a learner's
  status, and ``cdr.verified_status`` of it on a bridge (a few per iteration);
* ``bridge_status``: serialising + ``cdr.sign_status`` of a /bridge/status on the bridge
  plus ``cdr.bridge_status_ok`` of it on a learner (both ends of one status, ~2 Hz);
* ``cmd_sign``: ``TwistStampedTemplate.set`` with the robot's key minus the same without
  (the tag alone, in the bridge's session), ``cmd_verify``: ``links.command_ok`` on the
  bridge;
* ``reading_mac``: ``links.reading_auth`` of one Proximity (the bridge, per robot and
  step); ``reading_verify``: the learner's check of an authentic reading
  (``cdr.parse_proximity_auth``, the session pre-check, the MAC, ``ReadingGate.check``);
  ``reading_reject_forged``: the same for a forged reading of a random session (dropped
  by the cheap session check, no MAC) and ``reading_reject_bad_mac`` for one that claims
  the current session (dropped by the MAC);
* ``poses_tags``: ``links.poses_tags`` for ``--robots`` robots (one MAC each, per step);
* ``bridge_cmd`` / ``bridge_cmd_noauth``: the sim bridge's whole handler of one received
  command (``SimBridge._on_cmd_raw``: size, parse, range check, tag check, bookkeeping)
  in a real bridge node (4 robots, no DDS traffic), with and without keys;
  ``bridge_cmd_forged``: the same for a forged command (a flood: dropped by the MAC).

Numbers are medians over repeats of this process's CPU time (time.process_time: on a
loaded machine less noisy than wall time); still, compare within one run.
"""
from __future__ import annotations

import argparse
import hmac
import json
import os
import random
import statistics
import struct
import sys
import time
from pathlib import Path
from typing import Any, Callable

from rclpy.serialization import serialize_message
from swarm_msgs.msg import BridgeStatus, Candidate, LearnerStatus, PersonalBests

import numpy as np

from swarm_pso_node import auth, keyring, links
from swarm_pso_node.ros import cdr
from swarm_pso_node.ros.cdr import (TwistStampedTemplate, parse_pbest_header, sign_pbest,
                                    sign_status, verified_status)
from swarm_bringup.free_domain import REGISTRY, claim


def _per_call_us(fn: Callable[[int], Any], n: int, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        for i in range(n):
            fn(i)
        times.append((time.process_time() - t0) / n * 1e6)
    return statistics.median(times)


def message(particles: int, dim: int = 24) -> bytes:
    msg = PersonalBests(robot='robot_1', robot_index=1, epoch=0, iteration=7, round=0)
    msg.candidates = [Candidate(particle=p, born=6, is_pbest=True, position=[0.1 * p] * dim,
                                count=3, mean=0.4, m2=0.01) for p in range(particles)]
    return bytes(serialize_message(msg))


def bench(particles: int, n: int, repeats: int, robots: int = 4) -> list[dict[str, Any]]:
    rings = keyring.generate(max(4, robots))
    skew = auth.max_ahead_ns(30.0)
    signer = auth.Signer(rings['robot_1'].signing_key())
    public = {r: rings['robot_0'].public_key(r) for r in ('robot_1', 'robot_2', 'robot_3')}
    raw = message(particles)
    signed = [sign_pbest(raw, signer) for _ in range(n)]
    rows = []

    def row(name: str, us: float, size: int) -> None:
        rows.append({'name': f'auth_{name}', 'us_per_msg': round(us, 3), 'bytes': size,
                     'particles': particles})
        print(f'auth_{name:<24} {us:8.2f} us per message ({size} bytes)', file=sys.stderr,
              flush=True)

    row('pbest_sign', _per_call_us(lambda i: sign_pbest(raw, signer), n, repeats), len(raw))

    verifier = [auth.Verifier(public, skew)]

    def verify(i: int) -> None:
        head = parse_pbest_header(signed[i])
        assert verifier[0].check('robot_1', head[6], signed[i], head[7]) is None
    times = []
    for _ in range(repeats):
        verifier[0] = auth.Verifier(public, skew)   # fresh: every seq is new, none a replay
        times.append(_per_call_us(verify, n, 1))
    row('pbest_verify', statistics.median(times), len(raw))
    v = auth.Verifier(public, skew)
    row('pbest_reject_unsigned',
        _per_call_us(lambda i: v.check('robot_1', 1, raw, parse_pbest_header(raw)[7]), n,
                     repeats), len(raw))
    far = auth.Signer(rings['robot_1'].signing_key())
    far.last_seq = 2**63 - 10 * n * repeats
    ahead = sign_pbest(raw, far)

    def reject_ahead(i: int) -> None:
        head = parse_pbest_header(ahead)
        assert v.check('robot_1', head[6], ahead, head[7]) == 'ahead'
    row('pbest_reject_ahead', _per_call_us(reject_ahead, n, repeats), len(raw))

    def reject_replayed(i: int) -> None:        # signed[i] again, after the newest one
        head = parse_pbest_header(signed[i])
        assert verifier[0].check('robot_1', head[6], signed[i], head[7]) == 'replayed'
    row('pbest_reject_replayed', _per_call_us(reject_replayed, n, repeats), len(raw))
    tag_at = parse_pbest_header(signed[0])[7]
    hkey = rings['robot_1'].link('robot_1')
    body = signed[0][:tag_at] + signed[0][tag_at + auth.TAG_BYTES:]
    row('pbest_hmac_sign', _per_call_us(lambda i: hmac.digest(hkey, body, 'sha256'), n, repeats),
        len(raw))
    mac = hmac.digest(hkey, body, 'sha256')
    row('pbest_hmac_verify', _per_call_us(
        lambda i: hmac.compare_digest(mac, hmac.digest(hkey, signed[i][:tag_at]
                                                       + signed[i][tag_at + auth.TAG_BYTES:],
                                                       'sha256')), n, repeats), len(raw))

    status = LearnerStatus(robot='robot_1', phase='evaluating', algorithm='pso_nr',
                           neighbours=['robot_0', 'robot_2'], best_fitness=0.4)
    st_signer = auth.Signer(rings['robot_1'].signing_key(), auth.STATUS)
    row('status_sign', _per_call_us(
        lambda i: sign_status(bytes(serialize_message(status)), st_signer), n, repeats),
        len(serialize_message(status)))
    statuses = [sign_status(bytes(serialize_message(status)), st_signer) for _ in range(n)]
    sv = [auth.status_verifier(rings['bridge'], ['robot_1'], skew)]

    def verify_status(i: int) -> None:
        assert verified_status(sv[0], 'robot_1', statuses[i]) is not None
    times = []
    for _ in range(repeats):
        sv[0] = auth.status_verifier(rings['bridge'], ['robot_1'], skew)
        times.append(_per_call_us(verify_status, n, 1))
    row('status_verify', statistics.median(times), len(statuses[0]))

    bstatus = BridgeStatus(mode='lockstep', step=1234, sim_time=157.9, real_time_factor=40.0,
                           live_robots=[f'robot_{k}' for k in range(robots)])
    b_signer = auth.Signer(rings['bridge'].signing_key(), auth.BRIDGE_STATUS)
    bv = auth.bridge_status_verifier(rings['robot_1'], skew)

    def bridge_status(i: int) -> None:
        assert cdr.bridge_status_ok(bv, sign_status(bytes(serialize_message(bstatus)), b_signer))
    row('bridge_status', _per_call_us(bridge_status, n, repeats), len(serialize_message(bstatus)))

    key = rings['robot_1'].link('robot_1')
    session = keyring.new_session()
    plain = TwistStampedTemplate('robot_1/base_link')
    tagged = TwistStampedTemplate('robot_1/base_link', key)
    stamps = [struct.pack('<iI', i // 8, (i % 8) * 128_000_000) for i in range(n)]
    t_plain = _per_call_us(lambda i: plain.set(stamps[i], 0.05, 0.3), n, repeats)
    t_tagged = _per_call_us(lambda i: tagged.set(stamps[i], 0.05, 0.3, session), n, repeats)
    row('cmd_sign', t_tagged - t_plain, len(tagged.buf))
    frames = [tagged.set(stamps[i], 0.05, 0.3, session)[16:16 + len('robot_1/base_link#') + 32]
              for i in range(n)]
    row('cmd_verify', _per_call_us(lambda i: links.command_ok(key, session, frames[i], stamps[i],
                                                              0.05, 0.3), n, repeats),
        len(tagged.buf))
    rows += _readings(key, session, n, repeats, row)
    track = [rings['tracker'].track(f'robot_{k}') for k in range(robots)]
    names = [f'robot_{k}' for k in range(robots)]
    poses = np.random.default_rng(0).uniform(0, 1, (robots, 3))
    row(f'poses_tags_{robots}', _per_call_us(
        lambda i: links.poses_tags(track, session, links.poses_bytes(stamps[i], names, poses)),
        n, repeats), 0)
    for with_auth in (True, False):
        us = _bridge_cmd_us(rings, n, repeats, with_auth)
        row('bridge_cmd' + ('' if with_auth else '_noauth'), us, len(tagged.buf))
    row('bridge_cmd_forged', _bridge_cmd_us(rings, n, repeats, True, forged=True),
        len(tagged.buf))
    return rows


def _readings(key: bytes, session: bytes, n: int, repeats: int, row) -> list:
    """The reading rows (module docstring); ``row`` appends to the caller's rows."""
    values = np.random.default_rng(1).uniform(0, 1, (1, 9))
    tpl = cdr.ProximityTemplate(['robot_1'], ['robot_1/base_link'], 9, session, [key])
    stamps = [struct.pack('<iI', i // 8, (i % 8) * 128_000_000) for i in range(n)]
    row('reading_mac', _per_call_us(lambda i: links.reading_auth(
        key, session, 'robot_1', stamps[i], i, values[0], values[0]), n, repeats), 0)
    good = []
    for i in range(n):
        tpl.fill(stamps[i], i, values, values)
        good.append(tpl.message(0))
    forged_session = cdr.ProximityTemplate(['robot_1'], ['robot_1/base_link'], 9,
                                           keyring.new_session(now_ns=1), [b'\x00' * 32])
    forged_session.fill(stamps[0], 0, values, values)
    other = cdr.ProximityTemplate(['robot_1'], ['robot_1/base_link'], 9, session, [b'\x00' * 32])
    other.fill(stamps[0], 0, values, values)
    bad = [forged_session.message(0), other.message(0)]
    gate = [links.ReadingGate(key)]

    def check(data: bytes) -> str:
        g = gate[0]
        stamp, step, v, t, sess, tag = cdr.parse_proximity_auth(data)
        if not g.plausible_session(sess):
            g.reject_early()
            return g.UNAUTHENTICATED
        return g.check(sess, tag, links.reading_auth(key, sess, 'robot_1', stamp, step, v, t),
                       step)
    times = []
    for _ in range(repeats):
        gate[0] = links.ReadingGate(key)
        times.append(_per_call_us(lambda i: check(good[i]), n, 1))
    row('reading_verify', statistics.median(times), len(good[0]))
    assert check(good[-1]) == links.ReadingGate.OK
    for name, data in zip(('reading_reject_forged', 'reading_reject_bad_mac'), bad):
        us = _per_call_us(lambda i: check(data), n, repeats)
        assert check(data) == links.ReadingGate.UNAUTHENTICATED
        row(name, us, len(data))
    return []


def _bridge_cmd_us(rings: dict[str, keyring.Keyring], n: int, repeats: int,
                   with_auth: bool, forged: bool = False) -> float:
    """Microseconds per ``SimBridge._on_cmd_raw`` call for a robot's valid command (or,
    ``forged``, one tagged under a key the bridge does not know)."""
    import tempfile

    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from sim_bridge.bridge_node import SimBridge
    with tempfile.TemporaryDirectory() as tmp:
        path = keyring.write_all(tmp, rings)['bridge']          # the bridge's own file
        ctx = Context()
        args = ['--ros-args', '-p', 'robots:=4', '-p', f'auth:={str(with_auth).lower()}',
                '-p', f'keys_file:={path}', '-p', 'bridge.start_paused:=true']
        # A domain of its own and no discovery beyond this host: nobody else is talked to.
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        domain = claim(os.getpid(), random.Random())
        rclpy.init(args=args, context=ctx, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        try:
            bridge = SimBridge(context=ctx)
            key = ((b'\x00' * 32 if forged else rings['robot_1'].link('robot_1'))
                   if with_auth else None)
            tpl = TwistStampedTemplate('robot_1/base_link', key)
            stamp = bridge._stamp
            data = [tpl.set(stamp, 0.01 * (i % 5), 0.1, bridge.session) for i in range(n)]
            us = _per_call_us(lambda i: bridge._on_cmd_raw(1, data[i]), n, repeats)
            assert bridge.invalid_commands == 0
            assert (bridge.unauthenticated_commands > 0) == forged
            bridge.close()
            bridge.destroy_node()
        finally:
            ctx.try_shutdown()
            (REGISTRY / str(domain)).unlink(missing_ok=True)
    return us


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='fewer repeats')
    ap.add_argument('--json', metavar='FILE', help='write the rows as a JSON list')
    ap.add_argument('--particles', type=int, default=6,
                    help='personal bests per message (Table II: 24 particles / 4 robots = 6)')
    ap.add_argument('--robots', type=int, default=4, help='robots of the poses_tags row')
    args = ap.parse_args(argv)
    if args.robots < 1:
        ap.error('--robots must be >= 1')
    n, repeats = (2000, 3) if args.quick else (20000, 7)
    rows = bench(args.particles, n, repeats, args.robots)
    for r in rows:
        print(f"{r['name']:<28} {r['us_per_msg']:8.2f} us/msg  ({r['bytes']} B)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
