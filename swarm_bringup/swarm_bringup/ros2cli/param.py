"""``ros2 param``: list, get and set through a node's parameter services.

A node serves ``<node>/list_parameters``, ``get_parameters`` and ``set_parameters`` only if
something spins it; a node that does not (see docs/architecture.md section 10 for the
learner's wait loop) gives a one-line error here after ``--timeout``, never a hang.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Optional, Sequence

import yaml

from .common import (EXIT_ERROR, EXIT_OK, Session, ToolError, nonnegative_float,
                     normalise_name, run)

PROG = 'ros2 param'

# ParameterType values (rcl_interfaces/msg/ParameterType) -> (field, label of `get`).
_TYPES = {
    1: ('bool_value', 'Boolean value is:'),
    2: ('integer_value', 'Integer value is:'),
    3: ('double_value', 'Double value is:'),
    4: ('string_value', 'String value is:'),
    5: ('byte_array_value', 'Byte values are:'),
    6: ('bool_array_value', 'Boolean values are:'),
    7: ('integer_array_value', 'Integer values are:'),
    8: ('double_array_value', 'Double values are:'),
    9: ('string_array_value', 'String values are:'),
}
_TYPE_NAMES = {1: 'boolean', 2: 'integer', 3: 'double', 4: 'string', 5: 'byte array',
               6: 'boolean array', 7: 'integer array', 8: 'double array', 9: 'string array'}


def parameter_value(text: str) -> Any:
    """rcl_interfaces/msg/ParameterValue from a command-line string, typed as YAML reads it
    (as ros2cli does: 'true' is a bool, '3' an integer, '[1.0, 2.0]' a double array)."""
    from rcl_interfaces.msg import ParameterType, ParameterValue
    value = ParameterValue()
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError:
        parsed = text
    if isinstance(parsed, bool):
        value.type, value.bool_value = ParameterType.PARAMETER_BOOL, parsed
    elif isinstance(parsed, int):
        value.type, value.integer_value = ParameterType.PARAMETER_INTEGER, parsed
    elif isinstance(parsed, float):
        value.type, value.double_value = ParameterType.PARAMETER_DOUBLE, parsed
    elif isinstance(parsed, list) and parsed and all(isinstance(v, bool) for v in parsed):
        value.type, value.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, parsed
    elif isinstance(parsed, list) and parsed and all(
            isinstance(v, int) and not isinstance(v, bool) for v in parsed):
        value.type, value.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, parsed
    elif isinstance(parsed, list) and parsed and all(isinstance(v, float) for v in parsed):
        value.type, value.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, parsed
    elif isinstance(parsed, list) and parsed and all(isinstance(v, str) for v in parsed):
        value.type, value.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, parsed
    else:
        value.type, value.string_value = ParameterType.PARAMETER_STRING, text
    return value


def _plain(value: Any) -> Any:
    field, _ = _TYPES[value.type]
    raw = getattr(value, field)
    return raw.tolist() if hasattr(raw, 'tolist') else list(raw) if field.endswith(
        '_array_value') else raw


def _call(session: Session, node: str, service: str, srv_type: type, request: Any,
          timeout: float) -> Any:
    """Call ``<node>/<service>``, with the errors a user can act on."""
    session.wait_for_node(node, timeout)
    name = f'{node}/{service}'
    if not session.spin_for(timeout, lambda: bool(session.service_types(name))):
        raise ToolError(f"node '{node}' has no parameter services ({name} not in the graph)")
    client = session.node.create_client(srv_type, name)
    try:
        future = None
        if session.spin_for(timeout, client.service_is_ready):
            future = client.call_async(request)
            session.spin_for(timeout, future.done)
        if future is None or not future.done():
            raise ToolError(f"node '{node}' did not answer {name} within {timeout:g} s "
                            f"(its loop does not serve parameter services)")
        return future.result()
    finally:
        session.node.destroy_client(client)


def _list_one(session: Session, node: str, args: argparse.Namespace) -> list[str]:
    from rcl_interfaces.srv import DescribeParameters, ListParameters
    request = ListParameters.Request()
    request.prefixes = list(args.param_prefixes or [])
    names = sorted(_call(session, node, 'list_parameters', ListParameters, request,
                         args.timeout).result.names)
    if args.filter:
        import re
        names = [n for n in names if re.search(args.filter, n)]
    if not args.param_type:
        return [f'  {n}' for n in names]
    described = _call(session, node, 'describe_parameters', DescribeParameters,
                      DescribeParameters.Request(names=names), args.timeout).descriptors
    return [f'  {d.name} (type: {_TYPE_NAMES.get(d.type, "not set")})' for d in described]


def cmd_list(args: argparse.Namespace) -> int:
    with Session() as session:
        if args.node_name:
            node = normalise_name(args.node_name, 'node')
            lines = _list_one(session, node, args)
            if lines:
                print(*lines, sep="\n")
            return EXIT_OK
        session.spin_for(args.spin_time)
        services = dict(session.node.get_service_names_and_types())
        failed = 0
        for node in session.node_names(include_hidden=args.include_hidden_nodes):
            if f'{node}/list_parameters' not in services:
                continue
            try:
                lines = _list_one(session, node, args)
            except ToolError as exc:
                print(f'{PROG}: error: {exc}', file=sys.stderr)
                failed += 1
                continue
            print(f'{node}:')
            if lines:
                print(*lines, sep='\n')
    return EXIT_ERROR if failed else EXIT_OK


def cmd_get(args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import GetParameters
    node = normalise_name(args.node_name, 'node')
    with Session() as session:
        response = _call(session, node, 'get_parameters', GetParameters,
                         GetParameters.Request(names=[args.parameter_name]), args.timeout)
    if not response.values:
        raise ToolError(f"node '{node}' returned no value for '{args.parameter_name}'")
    value = response.values[0]
    if value.type not in _TYPES:
        print('Parameter not set.')
        return EXIT_ERROR
    _, label = _TYPES[value.type]
    shown = _plain(value)
    print(shown if args.hide_type else f'{label} {shown}')
    return EXIT_OK


def cmd_set(args: argparse.Namespace) -> int:
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    node = normalise_name(args.node_name, 'node')
    request = SetParameters.Request(parameters=[
        Parameter(name=args.parameter_name, value=parameter_value(args.value))])
    with Session() as session:
        response = _call(session, node, 'set_parameters', SetParameters, request,
                         args.timeout)
    result = response.results[0] if response.results else None
    if result is not None and result.successful:
        print('Set parameter successful')
        return EXIT_OK
    reason = result.reason if result is not None else 'no result'
    print('Setting parameter failed' + (f': {reason}' if reason else ''), file=sys.stderr)
    return EXIT_ERROR


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description="Read and change nodes' "
                                     'parameters (a subset of `ros2 param`).')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)

    def timeout(p: argparse.ArgumentParser) -> None:
        p.add_argument('--timeout', type=nonnegative_float, default=5.0, metavar='S',
                       help='seconds to wait for the node, its service and its answer '
                       '(default: 5)')

    p = sub.add_parser('list', help='list parameters',
                       description="List a node's parameters (every node's without a name).")
    p.add_argument('node_name', nargs='?', help='node name, e.g. /bridge')
    p.add_argument('--include-hidden-nodes', action='store_true', help='also hidden nodes')
    p.add_argument('--param-prefixes', nargs='+', default=[], metavar='PREFIX',
                   help='only parameters with these prefixes')
    p.add_argument('-t', '--param-type', action='store_true', help='print the types too')
    p.add_argument('--filter', metavar='REGEX', help='only names matching this regex')
    p.add_argument('--spin-time', type=nonnegative_float, default=1.0, metavar='S',
                   help='seconds to wait for discovery (default: 1)')
    timeout(p)
    p.set_defaults(func=cmd_list)

    p = sub.add_parser('get', help='get a parameter', description='Print a parameter.')
    p.add_argument('node_name', help='node name, e.g. /bridge')
    p.add_argument('parameter_name', help='parameter name, e.g. bridge.step_timeout')
    p.add_argument('--hide-type', action='store_true', help='print the value only')
    timeout(p)
    p.set_defaults(func=cmd_get)

    p = sub.add_parser('set', help='set a parameter',
                       description='Set a parameter; the value is read as YAML (true, 3, '
                       '0.5, [1, 2], text).')
    p.add_argument('node_name', help='node name, e.g. /bridge')
    p.add_argument('parameter_name', help='parameter name')
    p.add_argument('value', help='the new value')
    timeout(p)
    p.set_defaults(func=cmd_set)
    return parser


def main(argv: Optional[Sequence[str]] = None, prog: str = PROG) -> int:
    return run(build_parser(prog), argv)


if __name__ == '__main__':
    sys.exit(main())
