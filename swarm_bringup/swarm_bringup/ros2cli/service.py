"""``ros2 service``: list, type and call, with ros2cli's flags and output."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Optional, Sequence

import yaml

from .common import (EXIT_OK, Session, ToolError, fill_message, import_interface, is_hidden,
                     nonnegative_float, normalise_name, positive_float, run)

PROG = 'ros2 service'


def cmd_list(args: argparse.Namespace) -> int:
    with Session() as session:
        session.spin_for(args.spin_time)
        services = sorted(session.node.get_service_names_and_types())
    shown = [(n, t) for n, t in services if args.include_hidden_services or not is_hidden(n)]
    if args.count_services:
        print(len(shown))
        return EXIT_OK
    for name, types in shown:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return EXIT_OK


def _wait_for_service_types(session: Session, service: str, timeout: float) -> list[str]:
    if not session.spin_for(timeout, lambda: bool(session.service_types(service))):
        raise ToolError(f"service '{service}' not found (waited {timeout:g} s)")
    return session.service_types(service)


def cmd_type(args: argparse.Namespace) -> int:
    service = normalise_name(args.service_name, 'service')
    with Session() as session:
        types = _wait_for_service_types(session, service, args.timeout)
    for type_name in types:
        print(type_name)
    return EXIT_OK


def cmd_call(args: argparse.Namespace) -> int:
    service = normalise_name(args.service_name, 'service')
    srv_type = import_interface(args.service_type, 'srv')
    try:
        values = yaml.safe_load(args.values) if args.values.strip() else {}
    except yaml.YAMLError as exc:
        raise ToolError(f'the values are not YAML: {str(exc).splitlines()[0]}') from None
    request = fill_message(srv_type.Request(), values or {})
    with Session() as session:
        client = session.node.create_client(srv_type, service)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
        if not session.spin_for(args.timeout, client.service_is_ready):
            raise ToolError(f"service '{service}' is not available (waited "
                            f"{args.timeout:g} s)")
        period = 1.0 / args.rate if args.rate else None
        while True:
            started = time.monotonic()
            print(f'requester: making request: {request!r}\n', flush=True)
            future = client.call_async(request)
            if not session.spin_for(args.timeout, future.done):
                raise ToolError(f"service '{service}' did not answer within "
                                f"{args.timeout:g} s")
            print('response:')
            print(f'{future.result()!r}\n', flush=True)
            if period is None:
                break
            session.spin_for(max(0.0, started + period - time.monotonic()))
    return EXIT_OK


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description='Inspect and call ROS 2 '
                                     'services (a subset of `ros2 service`).')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    p = sub.add_parser('list', help='list services', description='List the services.')
    p.add_argument('-t', '--show-types', action='store_true', help='also print each type')
    p.add_argument('-c', '--count-services', action='store_true', help='only print the count')
    p.add_argument('--include-hidden-services', action='store_true',
                   help="include hidden services (a name token starting with '_')")
    p.add_argument('--spin-time', type=nonnegative_float, default=1.0, metavar='S',
                   help='seconds to wait for discovery (default: 1)')
    p.set_defaults(func=cmd_list)
    p = sub.add_parser('type', help='the type of a service',
                       description='Print the type of a service.')
    p.add_argument('service_name', help='service name, e.g. /bridge/pause')
    p.add_argument('--timeout', type=nonnegative_float, default=5.0, metavar='S',
                   help='seconds to wait for the service to appear (default: 5)')
    p.set_defaults(func=cmd_type)
    p = sub.add_parser('call', help='call a service',
                       description='Call a service with a request given as YAML and print '
                       'the response, e.g. std_srvs/srv/Trigger or std_srvs/srv/SetBool '
                       "'{data: true}'.")
    p.add_argument('service_name', help='service name, e.g. /bridge/pause')
    p.add_argument('service_type', help='service type pkg/srv/Name, e.g. std_srvs/srv/SetBool')
    p.add_argument('values', nargs='?', default='{}',
                   help="request fields as YAML, e.g. '{data: true}' (default: {})")
    p.add_argument('-r', '--rate', type=positive_float, default=None, metavar='N',
                   help='repeat the call at N Hz until Ctrl-C (default: once)')
    p.add_argument('--timeout', type=nonnegative_float, default=10.0, metavar='S',
                   help='seconds to wait for the service and for its answer (default: 10)')
    p.set_defaults(func=cmd_call)
    return parser


def main(argv: Optional[Sequence[str]] = None, prog: str = PROG) -> int:
    return run(build_parser(prog), argv)


if __name__ == '__main__':
    sys.exit(main())
