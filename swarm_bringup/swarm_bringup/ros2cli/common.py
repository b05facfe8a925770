"""What every ``scripts/ros2`` verb shares: the ROS session, type import, message text.

ros2cli (and rosidl_runtime_py) are not installable from the PyPI wheels
(docs/architecture.md section 2); this module is the small equivalent the verbs build on.
Errors meant for the user are ``ToolError``: one line on stderr, exit code 1.
"""

from __future__ import annotations

import argparse
import array
import importlib
import math
import os
import signal
import sys
import time
from typing import Any, Callable, Optional, Sequence

import yaml

EXIT_OK = 0
EXIT_ERROR = 1
DEFAULT_TRUNCATE = 128


SETTLE_QUIET_S = 1.5       # the graph unchanged this long: discovery has settled
SETTLE_MAX_S = 10.0        # ... or give up waiting for it to settle


class ToolError(Exception):
    """A user-facing error: printed as one line, exit code 1."""


def settle(snapshot: Callable[[], Any], spin: Callable[[float], None], min_s: float,
           quiet_s: float = SETTLE_QUIET_S, max_s: float = SETTLE_MAX_S,
           clock: Callable[[], float] = time.monotonic) -> Any:
    """``snapshot()`` once it has not changed for ``quiet_s`` (after at least ``min_s``,
    at most ``max(min_s, max_s)``), spinning meanwhile. Participants of a busy machine are
    discovered one by one, over seconds: a fixed wait printed a partial graph."""
    start = clock()
    last, changed = snapshot(), start
    while True:
        now = clock()
        if now - start >= max(min_s, max_s) or (now - start >= min_s
                                                and now - changed >= quiet_s):
            return last
        spin(0.1)
        current = snapshot()
        if current != last:
            last, changed = current, clock()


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


def fill_message(msg: Any, values: Any, path: str = '') -> Any:
    """Set the fields of ``msg`` from a (nested) dict, as ``ros2 topic pub`` takes YAML."""
    if values is None:
        return msg
    if not isinstance(values, dict):
        raise ToolError(f"expected a mapping of fields for '{path or type(msg).__name__}', "
                        f"got {values!r}")
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        where = f'{path}.{name}' if path else str(name)
        if name not in fields:
            raise ToolError(f"{type(msg).__name__} has no field '{where}'")
        current = getattr(msg, name)
        try:
            if is_message(current):
                fill_message(current, value, where)
            elif isinstance(value, list) and value and isinstance(value[0], dict):
                raise ToolError(f"field '{where}': sequences of messages are not supported")
            else:
                setattr(msg, name, value)
        except (TypeError, ValueError, AssertionError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ToolError(f"field '{where}': {reason}") from None
    return msg


def import_interface(type_name: str, kind: str = 'msg') -> type:
    """The class for 'pkg/msg/Name' (or 'pkg/srv/Name' with kind='srv'; 'pkg/Name' too)."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts) or parts[1] != kind:
        raise ToolError(f"invalid {'message' if kind == 'msg' else 'service'} type "
                        f"'{type_name}' (expected pkg/{kind}/Name)")
    pkg, _, name = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
    except ImportError:
        raise ToolError(f"cannot import {'message' if kind == 'msg' else 'service'} "
                        f"package '{pkg}': is it built and scripts/env.sh sourced?") from None
    cls = getattr(module, name, None)
    ok = isinstance(cls, type) and (is_message(cls()) if kind == 'msg'
                                    else hasattr(cls, 'Request') and hasattr(cls, 'Response'))
    if not ok:
        raise ToolError(f"{'message' if kind == 'msg' else 'service'} type '{type_name}' "
                        f"not found in package '{pkg}'")
    return cls


def import_message_type(type_name: str) -> type:
    return import_interface(type_name, 'msg')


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


def normalise_name(name: str, what: str = 'topic') -> str:
    """Fully qualified, validated topic/service/node name ('/' is prepended if relative)."""
    from rclpy.validate_full_topic_name import (InvalidTopicNameException,
                                                 validate_full_topic_name)
    full = name if name.startswith('/') else '/' + name
    try:
        validate_full_topic_name(full)
    except InvalidTopicNameException as exc:
        reason = str(exc).splitlines()[0].rstrip(':')
        raise ToolError(f"invalid {what} name '{name}': {reason}") from None
    return full


def normalise_topic(name: str) -> str:
    return normalise_name(name, 'topic')


def is_hidden(name: str) -> bool:
    """ros2cli's rule: a name token starting with '_' is hidden."""
    return any(token.startswith('_') for token in name.split('/'))


# --------------------------------------------------------------------------------------
# ROS session
# --------------------------------------------------------------------------------------


class Session:
    """A private rclpy context with one hidden node and an executor."""

    def __init__(self, prefix: str = '_ros2cli') -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        self.context = Context()
        # Python's own SIGINT handling (KeyboardInterrupt) gives a clean exit 0.
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        # A leading underscore hides the node from node listings, as ros2cli does.
        self.node = Node(f'{prefix}_{os.getpid()}', context=self.context,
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

    def settled(self, snapshot: Callable[[], Any], min_s: float) -> Any:
        """The graph view ``snapshot()`` once discovery has settled (see ``settle``)."""
        return settle(snapshot, lambda t: self.executor.spin_once(timeout_sec=t), min_s)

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

    def node_names(self, include_hidden: bool = False) -> list[str]:
        """Fully qualified names of the nodes in the graph, sorted."""
        names = set()
        for name, namespace in self.node.get_node_names_and_namespaces():
            full = namespace.rstrip('/') + '/' + name
            if include_hidden or not is_hidden(full):
                names.add(full)
        return sorted(names)

    def wait_for_node(self, full_name: str, timeout: float) -> tuple[str, str]:
        """(name, namespace) of a node once it is in the graph; ToolError after timeout."""
        if not self.spin_for(timeout, lambda: full_name in self.node_names(True)):
            raise ToolError(f"node '{full_name}' not found (waited {timeout:g} s; "
                            f"is ROS_DOMAIN_ID the run's?)")
        namespace, _, name = full_name.rpartition('/')
        return name, namespace or '/'

    def service_types(self, service: str) -> list[str]:
        return dict(self.node.get_service_names_and_types()).get(service, [])

    def call(self, srv_type: type, service: str, request: Any, timeout: float) -> Any:
        """Call ``service`` and return the response; ToolError if nobody answers in time."""
        client = self.node.create_client(srv_type, service)
        try:
            if not self.spin_for(timeout, client.service_is_ready):
                raise ToolError(f"service '{service}' is not available (waited {timeout:g} s)")
            future = client.call_async(request)
            if not self.spin_for(timeout, future.done):
                raise ToolError(f"service '{service}' did not answer within {timeout:g} s")
            return future.result()
        finally:
            self.node.destroy_client(client)


# --------------------------------------------------------------------------------------
# Command line helpers
# --------------------------------------------------------------------------------------


def operator_key(path: str) -> bytes:
    """The operator key of a key file (RUN/keys/operator.keys); ToolError (one line) if
    the file is unusable or holds none."""
    from swarm_pso_node import control, keyring
    try:
        return control.load_operator_key(path)
    except keyring.KeysError as exc:
        raise ToolError(str(exc)) from None


def nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"'{text}' must be a finite number >= 0")
    return value


def positive_float(text: str) -> float:
    value = nonnegative_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"'{text}' must be > 0")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"'{text}' must be >= 1")
    return value


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(parser: argparse.ArgumentParser, argv: Optional[Sequence[str]]) -> int:
    """Parse ``argv``, run ``args.func(args)``; one-line errors, clean Ctrl-C/SIGTERM."""
    args = parser.parse_args(argv)
    # SIGTERM ends like Ctrl-C: the node is destroyed cleanly and the exit code is 0.
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    try:
        return args.func(args)
    except ToolError as exc:
        print(f'{parser.prog}: error: {exc}', file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        return EXIT_OK
    except BrokenPipeError:
        # `ros2 topic echo ... | head`: the reader left; exit quietly without a traceback.
        sys.stderr.close()
        return EXIT_OK
