"""Topic inspection on rclpy's graph API: a small stand-in for ``ros2 topic``.

ros2cli is not installable from the PyPI wheels (docs/architecture.md section 2), so this gives the
everyday subset: ``list``, ``info``, ``echo`` and ``hz``. Run it as ``scripts/topic ...``
(which sources scripts/env.sh) or ``python -m swarm_pso_node.tools.topic ...``.

Nothing waits forever unless asked: commands that need a topic wait for it to appear in
the graph for ``--timeout`` seconds, and ``echo``/``hz`` stop after ``--duration`` seconds
when given. Errors are one line on stderr and a non-zero exit code.
"""

from __future__ import annotations

import argparse
import array
import importlib
import math
import os
import signal
import statistics
import sys
import time
from collections import deque
from typing import Any, Callable, Optional, Sequence

import yaml

PROG = 'topic'
EXIT_OK = 0
EXIT_ERROR = 1
DEFAULT_TRUNCATE = 128


class ToolError(Exception):
    """A user-facing error: printed as one line, exit code 1."""


# --------------------------------------------------------------------------------------
# Message conversion (no rosidl_runtime_py in the wheels, so a small equivalent)
# --------------------------------------------------------------------------------------


def is_message(value: Any) -> bool:
    return hasattr(value, 'get_fields_and_field_types') and hasattr(value, '__slots__')


def to_plain(value: Any, truncate_length: Optional[int] = None, no_arr: bool = False,
             no_str: bool = False) -> Any:
    """Convert a message field value to plain Python (dict/list/str/int/float/bool).

    Messages become dicts in field order, sequences (lists, array.array, numpy arrays)
    become lists, bytes become lists of ints. With ``truncate_length``, longer strings
    and sequences are cut and end with '...', like ``ros2 topic echo``.
    """
    if is_message(value):
        return message_to_dict(value, truncate_length, no_arr, no_str)
    if isinstance(value, (bytes, bytearray)):
        value = list(value)
    elif isinstance(value, array.array) or hasattr(value, 'tolist'):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if no_arr:
            return f'<sequence type: {len(value)} elements>'
        items = [to_plain(v, truncate_length, no_arr, no_str) for v in value]
        if truncate_length is not None and len(items) > truncate_length:
            items = items[:truncate_length] + ['...']
        return items
    if isinstance(value, str):
        if no_str:
            return '<string length: %d>' % len(value)
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
    return value


def message_to_dict(msg: Any, truncate_length: Optional[int] = None, no_arr: bool = False,
                    no_str: bool = False) -> dict[str, Any]:
    """A message as a dict of plain values in field order (recursive)."""
    return {field: to_plain(getattr(msg, field), truncate_length, no_arr, no_str)
            for field in msg.get_fields_and_field_types()}


def message_to_yaml(msg: Any, truncate_length: Optional[int] = DEFAULT_TRUNCATE,
                    no_arr: bool = False, no_str: bool = False) -> str:
    """A message (or plain value) as block-style YAML, as ``ros2 topic echo`` prints it."""
    data = to_plain(msg, truncate_length, no_arr, no_str)
    # A scalar (selected with --field) dumps as 'value\n...': drop the end marker.
    return yaml.dump(data, sort_keys=False, default_flow_style=False, allow_unicode=True,
                     width=10 ** 6, explicit_end=False).rstrip('\n').removesuffix('\n...')


def import_message_type(type_name: str) -> type:
    """The message class for 'pkg/msg/Name' (also accepts 'pkg/Name')."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != 'msg':
        raise ToolError(f"invalid message type '{type_name}' (expected pkg/msg/Name)")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
    except ImportError:
        raise ToolError(f"cannot import message package '{pkg}': is it built and "
                        f"scripts/env.sh sourced?") from None
    cls = getattr(module, name, None)
    if not isinstance(cls, type) or not is_message(cls()):
        raise ToolError(f"message type '{type_name}' not found in package '{pkg}'")
    return cls


def select_field(msg: Any, field_path: Optional[str]) -> Any:
    """The sub-field 'a.b.c' of a message (for --field)."""
    if not field_path:
        return msg
    value = msg
    for name in field_path.split('.'):
        if not is_message(value) or name not in value.get_fields_and_field_types():
            raise ToolError(f"message has no field '{field_path}'")
        value = getattr(value, name)
    return value


def normalise_topic(name: str) -> str:
    """Fully qualified, validated topic name ('/' is prepended to relative names)."""
    from rclpy.validate_full_topic_name import (InvalidTopicNameException,
                                                 validate_full_topic_name)
    full = name if name.startswith('/') else '/' + name
    try:
        validate_full_topic_name(full)
    except InvalidTopicNameException as exc:
        reason = str(exc).splitlines()[0].rstrip(':')
        raise ToolError(f"invalid topic name '{name}': {reason}") from None
    return full


# --------------------------------------------------------------------------------------
# ROS session
# --------------------------------------------------------------------------------------


class Session:
    """A private rclpy context with one hidden node and an executor."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        self.context = Context()
        # Python's own SIGINT handling (KeyboardInterrupt) gives a clean exit 0.
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        # A leading underscore hides the node from node listings, as ros2cli does.
        self.node = Node(f'_topic_tool_{os.getpid()}', context=self.context,
                         enable_rosout=False, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self) -> 'Session':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def spin_for(self, seconds: float, until: Optional[Callable[[], bool]] = None) -> bool:
        """Spin for ``seconds`` (forever if negative) or until ``until()`` is true."""
        deadline = math.inf if seconds < 0 else time.monotonic() + seconds
        while True:
            if until is not None and until():
                return True
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return until() if until is not None else True
            self.executor.spin_once(timeout_sec=min(0.1, remaining))

    def topic_types(self, topic: str) -> list[str]:
        return dict(self.node.get_topic_names_and_types()).get(topic, [])

    def wait_for_topic(self, topic: str, timeout: float) -> list[str]:
        """Types of ``topic`` once it is in the graph; ToolError after ``timeout`` s."""
        if not self.spin_for(timeout, lambda: bool(self.topic_types(topic))):
            raise ToolError(f"topic '{topic}' did not appear within {timeout:g} s")
        return self.topic_types(topic)

    def resolve_type(self, topic: str, type_name: Optional[str], timeout: float) -> type:
        if type_name:
            return import_message_type(type_name)
        types = self.wait_for_topic(topic, timeout)
        if len(types) > 1:
            raise ToolError(f"topic '{topic}' has several types ({', '.join(types)}); "
                            f"give one as the type argument")
        return import_message_type(types[0])

    def qos_for(self, topic: str, reliability: Optional[str], durability: Optional[str],
                depth: int) -> Any:
        """QoS compatible with every current publisher unless overridden.

        Reliable only if all publishers are reliable, transient-local only if all are
        (a stricter subscription would not match the others), as ros2cli does.
        """
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        pubs = self.node.get_publishers_info_by_topic(topic)
        if reliability is None:
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for p in pubs)
            reliability = 'reliable' if reliable else 'best_effort'
        if durability is None:
            latched = bool(pubs) and all(
                p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
            durability = 'transient_local' if latched else 'volatile'
        return QoSProfile(depth=depth,
                          reliability=ReliabilityPolicy[reliability.upper()],
                          durability=DurabilityPolicy[durability.upper()])


# --------------------------------------------------------------------------------------
# Commands
# --------------------------------------------------------------------------------------


def is_hidden(topic: str) -> bool:
    return any(token.startswith('_') for token in topic.split('/'))


def cmd_list(args: argparse.Namespace) -> int:
    with Session() as session:
        session.spin_for(args.spin_time)
        topics = sorted(session.node.get_topic_names_and_types())
    for name, types in topics:
        if is_hidden(name) and not args.include_hidden:
            continue
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return EXIT_OK


def _policy_name(value: Any) -> str:
    return getattr(value, 'name', str(value))


def _duration_text(duration: Any) -> str:
    nanoseconds = getattr(duration, 'nanoseconds', None)
    if nanoseconds is None or nanoseconds >= 2 ** 63 - 1 or nanoseconds == 0x7FFFFFFFFFFFFFFF:
        return 'Infinite'
    return f'{nanoseconds} nanoseconds'


def cmd_info(args: argparse.Namespace) -> int:
    topic = normalise_topic(args.topic)
    with Session() as session:
        # Endpoints are discovered one by one: give discovery its spin time even after
        # the topic itself showed up, so the counts are complete.
        session.spin_for(args.spin_time)
        types = session.wait_for_topic(topic, args.timeout)
        pubs = session.node.get_publishers_info_by_topic(topic)
        subs = session.node.get_subscriptions_info_by_topic(topic)
    print(f"Type: {', '.join(types)}")
    print(f'Publisher count: {len(pubs)}')
    if args.verbose:
        _print_endpoints(pubs)
    print(f'Subscription count: {len(subs)}')
    if args.verbose:
        _print_endpoints(subs)
    return EXIT_OK


def _print_endpoints(endpoints: Sequence[Any]) -> None:
    for info in endpoints:
        qos = info.qos_profile
        print()
        print(f'Node name: {info.node_name}')
        print(f'Node namespace: {info.node_namespace}')
        print(f'Topic type: {info.topic_type}')
        print(f'Endpoint type: {_policy_name(info.endpoint_type)}')
        print(f"GID: {'.'.join(f'{b:02x}' for b in info.endpoint_gid)}")
        print('QoS profile:')
        print(f'  Reliability: {_policy_name(qos.reliability)}')
        print(f'  History (Depth): {_policy_name(qos.history)} ({qos.depth})')
        print(f'  Durability: {_policy_name(qos.durability)}')
        print(f'  Lifespan: {_duration_text(qos.lifespan)}')
        print(f'  Deadline: {_duration_text(qos.deadline)}')
        print(f'  Liveliness: {_policy_name(qos.liveliness)}')
        print(f'  Liveliness lease duration: {_duration_text(qos.liveliness_lease_duration)}')
    if endpoints:
        print()


def cmd_echo(args: argparse.Namespace) -> int:
    topic = normalise_topic(args.topic)
    wanted = 1 if args.once else args.count   # 0: until Ctrl-C or --duration
    truncate = None if args.full_length else args.truncate_length
    received = 0

    with Session() as session:
        msg_type = session.resolve_type(topic, args.type, args.timeout)
        qos = session.qos_for(topic, args.qos_reliability, args.qos_durability, args.qos_depth)

        def on_message(msg: Any) -> None:
            nonlocal received
            if wanted and received >= wanted:
                return
            value = select_field(msg, args.field)
            print(message_to_yaml(value, truncate, args.no_arr, args.no_str))
            print('---', flush=True)
            received += 1

        session.node.create_subscription(msg_type, topic, on_message, qos)
        duration = args.duration if args.duration is not None else -1.0
        session.spin_for(duration, (lambda: received >= wanted) if wanted else None)
    if wanted and received < wanted:
        print(f'{PROG}: error: received {received} of {wanted} messages on {topic} within '
              f'{args.duration:g} s', file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK


class RateMeter:
    """Receive-rate statistics over a sliding window of message arrival times."""

    def __init__(self, window: int) -> None:
        self.stamps: deque[float] = deque(maxlen=window + 1)
        self.total = 0

    def tick(self, stamp: float) -> None:
        self.stamps.append(stamp)
        self.total += 1

    def summary(self) -> Optional[str]:
        if len(self.stamps) < 2:
            return None
        stamps = list(self.stamps)
        gaps = [b - a for a, b in zip(stamps, stamps[1:])]
        mean = statistics.fmean(gaps)
        if mean <= 0:
            return None
        std = statistics.pstdev(gaps)
        return (f'average rate: {1.0 / mean:.3f}\n'
                f'\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s std dev: {std:.5f}s '
                f'window: {len(gaps)}')


def cmd_hz(args: argparse.Namespace) -> int:
    topic = normalise_topic(args.topic)
    meter = RateMeter(args.window)
    last_report = None
    with Session() as session:
        msg_type = session.resolve_type(topic, args.type, args.timeout)
        qos = session.qos_for(topic, args.qos_reliability, args.qos_durability, args.qos_depth)
        # raw=True: only arrival times matter, so skip deserialising the messages.
        session.node.create_subscription(msg_type, topic, lambda _msg: meter.tick(
            time.monotonic()), qos, raw=True)
        start = time.monotonic()
        next_print = start + args.interval
        while args.duration is None or time.monotonic() - start < args.duration:
            session.executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_print:
                next_print += args.interval
                report = meter.summary()
                if report is not None:
                    print(report, flush=True)
                    last_report = report
                elif meter.total == 0:
                    print('no new messages', flush=True)
    final = meter.summary()
    if final is not None and final != last_report:
        print(final, flush=True)
    if final is None:
        print(f'{PROG}: error: fewer than 2 messages received on {topic}', file=sys.stderr)
        return EXIT_ERROR
    return EXIT_OK


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"'{text}' must be a finite number >= 0")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"'{text}' must be >= 1")
    return value


def _add_subscription_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('topic', help='topic name, e.g. /robot_0/proximity')
    parser.add_argument('type', nargs='?', default=None,
                        help='message type pkg/msg/Name (default: discovered from the graph)')
    parser.add_argument('--timeout', type=_positive_float, default=10.0, metavar='S',
                        help='seconds to wait for the topic to appear (default: 10)')
    parser.add_argument('--duration', type=_positive_float, default=None, metavar='S',
                        help='stop after S seconds (default: run until Ctrl-C)')
    parser.add_argument('--qos-reliability', choices=['reliable', 'best_effort'],
                        help='override the reliability matched to the publishers')
    parser.add_argument('--qos-durability', choices=['volatile', 'transient_local'],
                        help='override the durability matched to the publishers')
    parser.add_argument('--qos-depth', type=_positive_int, default=10, metavar='N',
                        help='subscription queue depth (default: 10)')


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description='Inspect ROS 2 topics (a subset of `ros2 topic`). Uses '
        'ROS_DOMAIN_ID and the other ROS environment variables like any node.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)

    p = sub.add_parser('list', help='list topics', description='List the topics in the graph.')
    p.add_argument('-t', '--show-types', action='store_true', help='also print each type')
    p.add_argument('--include-hidden', action='store_true',
                   help="include hidden topics (a name token starting with '_')")
    p.add_argument('--spin-time', type=_positive_float, default=1.0, metavar='S',
                   help='seconds to wait for discovery (default: 1)')
    p.set_defaults(func=cmd_list)

    p = sub.add_parser('info', help='type and endpoints of a topic',
                       description='Print the type and publisher/subscription counts.')
    p.add_argument('topic', help='topic name')
    p.add_argument('-v', '--verbose', action='store_true',
                   help='print every endpoint with its node and QoS')
    p.add_argument('--timeout', type=_positive_float, default=5.0, metavar='S',
                   help='seconds to wait for the topic to appear (default: 5)')
    p.add_argument('--spin-time', type=_positive_float, default=1.0, metavar='S',
                   help='seconds to wait for discovery of all endpoints (default: 1)')
    p.set_defaults(func=cmd_info)

    p = sub.add_parser('echo', help='print messages as YAML',
                       description='Print the messages of a topic as YAML documents '
                       "separated by '---'.")
    _add_subscription_options(p)
    p.add_argument('--once', action='store_true', help='print one message and exit')
    p.add_argument('--count', type=_positive_int, default=0, metavar='N',
                   help='print N messages and exit')
    p.add_argument('--field', metavar='A.B', help='print only this (nested) field')
    p.add_argument('--truncate-length', type=_positive_int, default=DEFAULT_TRUNCATE,
                   metavar='N', help='cut strings and sequences longer than N (default: 128)')
    p.add_argument('--full-length', action='store_true', help='never truncate')
    p.add_argument('--no-arr', action='store_true', help='print sequence sizes only')
    p.add_argument('--no-str', action='store_true', help='print string lengths only')
    p.set_defaults(func=cmd_echo)

    p = sub.add_parser('hz', help='print the receive rate',
                       description='Print the rate at which messages arrive (wall clock).')
    _add_subscription_options(p)
    p.add_argument('--window', type=_positive_int, default=10000, metavar='N',
                   help='number of intervals the statistics cover (default: 10000)')
    p.add_argument('--interval', type=_positive_float, default=1.0, metavar='S',
                   help='seconds between reports (default: 1)')
    p.set_defaults(func=cmd_hz)
    return parser


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    # SIGTERM ends like Ctrl-C: the node is destroyed cleanly and the exit code is 0.
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    try:
        return args.func(args)
    except ToolError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        return EXIT_OK
    except BrokenPipeError:
        # `topic echo ... | head`: the reader left; exit quietly without a traceback.
        sys.stderr.close()
        return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
