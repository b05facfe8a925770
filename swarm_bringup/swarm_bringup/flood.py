"""Flood /swarm/pbest with valid-looking personal bests, or a robot's cmd_vel or
proximity with forged ones (a fault-injection tool).

    python -m swarm_bringup.flood --rate 35000 --duration 20 [--senders robot_1,robot_9]
    python -m swarm_bringup.flood --topic cmd_vel --rate 2000 --senders robot_1

``--topic cmd_vel`` / ``proximity``: well-formed TwistStamped / Proximity messages for
each sender's topic (``/robot_k/cmd_vel``, ``/robot_k/proximity``) with random stamps,
sessions and tags (they never verify: an outsider holds no link key), 16 variants per
sender cycled.

``--capture FILE`` records what goes over the senders' cmd_vel instead (one hex line per
serialised message, until ``--duration`` or SIGINT/SIGTERM); ``--replay FILE`` then
publishes those bytes again, cycled, at ``--rate`` (a replay attack, e.g. after
``--resume``: the captured commands belong to an earlier bridge session).

Stands in for a misbehaving or hostile process on the swarm's domain: it publishes
well-formed ``PersonalBests`` messages (the right dimension, plausible statistics,
iteration 0) under the given sender names as fast as ``--rate`` asks, for at most
``--duration`` seconds and ``--count`` messages, then prints one JSON line with what it
sent. It is bounded on purpose (at most 600 s and 50 million messages) and refuses to
run unless discovery is limited to this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST,
which it sets when unset): it is a test tool, not something to point at a network.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

MAX_DURATION_S = 600.0
MAX_COUNT = 50_000_000


def _messages(senders: list[str], dim: int, particles: int, vary: bool) -> list[bytes]:
    import numpy as np
    from rclpy.serialization import serialize_message
    from swarm_msgs.msg import Candidate, PersonalBests
    out = []
    rng = np.random.default_rng(0)
    for variant in range(16 if vary else 1):
        for name in senders:
            msg = PersonalBests()
            msg.robot = name
            try:
                msg.robot_index = int(name.rsplit('_', 1)[1])
            except (IndexError, ValueError):
                msg.robot_index = 0
            msg.epoch = 0
            msg.iteration = 0
            msg.round = variant
            cands = []
            for p in range(particles):
                c = Candidate()
                c.particle = p
                c.born = 0
                c.is_pbest = True
                c.position = rng.uniform(-1, 1, dim)
                c.count = 1
                c.mean = 0.1
                c.m2 = 0.0
                cands.append(c)
            msg.candidates = cands
            out.append(bytes(serialize_message(msg)))
    return out


def _link_messages(topic: str, senders: list[str], dim: int) -> list[bytes]:
    """Forged commands or readings: plausible fields, random stamp, session and tag."""
    import numpy as np
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import serialize_message
    from swarm_msgs.msg import Proximity
    rng = np.random.default_rng(1)
    out = []
    for variant in range(16):
        for name in senders:
            if topic == 'cmd_vel':
                msg = TwistStamped()
                msg.header.frame_id = f'{name}/base_link#' + rng.bytes(16).hex()
                msg.twist.linear.x, msg.twist.angular.z = 0.05, 0.1
            else:
                msg = Proximity(robot=name, step=int(rng.integers(0, 1 << 20)))
                msg.header.frame_id = f'{name}/base_link'
                msg.values = [0.0] * dim
                msg.true_values = [0.0] * dim
                msg.session = list(rng.bytes(16))
                msg.auth = list(rng.bytes(32))
            msg.header.stamp.sec = int(rng.integers(0, 1000))
            msg.header.stamp.nanosec = int(rng.integers(0, 1_000_000_000))
            out.append(bytes(serialize_message(msg)))
    return out


def _capture(node, args, senders: list[str]) -> int:
    """--capture: write every serialised cmd_vel of the senders as a hex line."""
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import ExternalShutdownException

    from swarm_pso_node.ros import qos
    out = open(args.capture, 'w')
    count = [0]

    def got(data: bytes) -> None:
        out.write(bytes(data).hex() + '\n')
        out.flush()
        count[0] += 1
    topics = [qos.robot_topic(s, qos.CMD_VEL) for s in senders]
    for topic in topics:
        node.create_subscription(TwistStamped, topic, got, qos.COMMAND_QOS, raw=True)
    end = time.monotonic() + args.duration
    try:
        # Started only once every sender's publisher is seen (its learner is up), so that
        # whoever waits for capture_start can let the swarm run and nothing is missed.
        deadline = time.monotonic() + args.wait_subscribers
        while (min(node.count_publishers(t) for t in topics) == 0 and rclpy.ok()
               and time.monotonic() < deadline):
            rclpy.spin_once(node, timeout_sec=0.05)
        print(json.dumps({'event': 'capture_start', 'file': args.capture,
                          'publishers': min(node.count_publishers(t) for t in topics)}),
              flush=True)
        while rclpy.ok() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        out.close()
        print(json.dumps({'event': 'capture_done', 'messages': count[0]}), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='flood', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rate', type=float, default=35000.0, help='messages per second (target)')
    ap.add_argument('--duration', type=float, default=10.0, help=f'seconds (<= {MAX_DURATION_S:g})')
    ap.add_argument('--count', type=int, default=MAX_COUNT, help='stop after this many messages')
    ap.add_argument('--senders', default='robot_1',
                    help='comma-separated sender names to claim (default robot_1)')
    ap.add_argument('--topic', choices=('pbest', 'cmd_vel', 'proximity'), default='pbest',
                    help="what to flood (default pbest); cmd_vel and proximity go to each "
                         "sender's own topic")
    ap.add_argument('--dim', type=int, default=24,
                    help='candidate dimension (smoke: 24); IR values of a proximity flood')
    ap.add_argument('--particles', type=int, default=2, help='candidates per message')
    ap.add_argument('--vary', action='store_true',
                    help='cycle through 16 different messages per sender (not byte-identical)')
    ap.add_argument('--capture', metavar='FILE',
                    help="record the senders' cmd_vel to FILE instead of flooding")
    ap.add_argument('--replay', metavar='FILE',
                    help='publish the commands recorded with --capture (cmd_vel)')
    ap.add_argument('--wait-subscribers', type=float, default=30.0,
                    help='wait up to this long for a subscriber before flooding (with '
                         '--capture: for a publisher of each sender)')
    args = ap.parse_args(argv)
    if not 0 < args.duration <= MAX_DURATION_S:
        ap.error(f'--duration must be in (0, {MAX_DURATION_S:g}]')
    if not 0 < args.count <= MAX_COUNT:
        ap.error(f'--count must be in [1, {MAX_COUNT}]')
    if args.rate <= 0:
        ap.error('--rate must be > 0')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    if os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] != 'LOCALHOST':
        print('flood: refusing to run unless ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST',
              file=sys.stderr)
        return 2

    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.node import Node
    from swarm_msgs.msg import PersonalBests, Proximity

    from swarm_pso_node.ros import qos
    senders = [s for s in args.senders.split(',') if s]
    if args.capture or args.replay:
        args.topic = 'cmd_vel'
    rclpy.init()
    node = Node(f'{args.topic}_flood')
    if args.capture:
        return _capture(node, args, senders)
    try:
        if args.replay:
            pubs = [node.create_publisher(TwistStamped, qos.robot_topic(s, qos.CMD_VEL),
                                          qos.COMMAND_QOS) for s in senders[:1]]
            payloads = [bytes.fromhex(line) for line in Path(args.replay).read_text().split()]
            if not payloads:
                print(f'flood: nothing recorded in {args.replay}', file=sys.stderr)
                return 2
        elif args.topic == 'pbest':
            pubs = [node.create_publisher(PersonalBests, qos.PBEST, qos.PBEST_QOS)]
            payloads = _messages(senders, args.dim, args.particles, args.vary)
        else:
            kind, name, profile = ((TwistStamped, qos.CMD_VEL, qos.COMMAND_QOS)
                                   if args.topic == 'cmd_vel'
                                   else (Proximity, qos.PROXIMITY, qos.SENSOR_QOS))
            pubs = [node.create_publisher(kind, qos.robot_topic(s, name), profile)
                    for s in senders]
            payloads = _link_messages(args.topic, senders, args.dim)
        deadline = time.monotonic() + args.wait_subscribers
        while (min(p.get_subscription_count() for p in pubs) == 0
               and time.monotonic() < deadline):
            time.sleep(0.05)
        print(json.dumps({'event': 'flood_start', 'topic': args.topic,
                          'subscribers': min(p.get_subscription_count() for p in pubs),
                          'rate': args.rate}), flush=True)
        sent = 0
        start = time.monotonic()
        done = False
        end = start + args.duration
        batch = max(1, int(args.rate / 1000))        # publish in ~1 ms batches
        n = len(payloads)
        publish = [pubs[i % len(pubs)].publish for i in range(n)]   # payload i: sender i % S
        while sent < args.count:
            now = time.monotonic()
            if now >= end:
                break
            due = min(args.count, int((now - start) * args.rate) + batch)
            while sent < due:
                publish[sent % n](payloads[sent % n])
                sent += 1
            slack = start + sent / args.rate - time.monotonic()
            if slack > 0:
                time.sleep(slack)
        done = True
    except KeyboardInterrupt:
        pass
    finally:
        if 'start' in locals():
            elapsed = time.monotonic() - start
            print(json.dumps({'event': 'flood_done', 'sent': sent, 'seconds': round(elapsed, 3),
                              'rate': round(sent / elapsed, 1) if elapsed > 0 else None,
                              'interrupted': not done}), flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
