"""``ros2 bridge``: the operator's control of the sim bridge: pause, resume, reset.

The bridge serves ``/bridge/pause`` and ``/bridge/reset`` only to requests tagged with the
operator key (swarm_pso_node/control.py); this verb signs them with the run's operator key
file and prints the bridge's answer (a refusal says why, exit 1):

    scripts/ros2 bridge pause --keys RUN/keys/operator.keys
    scripts/ros2 bridge resume --keys RUN/keys/operator.keys
    scripts/ros2 bridge reset --keys RUN/keys/operator.keys

Without ``--keys`` the requests go unsigned: only a bridge run with ``auth`` off serves them.
While more than one node serves the service (another run on the same ROS_DOMAIN_ID), the
verb waits (``--timeout``) and then fails naming them: the first answer would win.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any, Optional, Sequence

from .common import EXIT_ERROR, EXIT_OK, Session, ToolError, nonnegative_float, operator_key, run

PROG = 'ros2 bridge'


def cmd_control(args: argparse.Namespace) -> int:
    from swarm_pso_node.ros.control_client import ControlClients
    key = operator_key(args.keys) if args.keys else None
    with Session() as session:
        clients = ControlClients(session.node, key)
        client = clients.reset if args.command == 'reset' else clients.pause
        if not session.spin_for(args.timeout, client.service_is_ready):
            raise ToolError(f"service '{client.srv_name}' is not available (waited "
                            f'{args.timeout:g} s): is the sim bridge running on this '
                            'ROS_DOMAIN_ID?')
        # Every server gets the request and the first answer wins: another run's bridge
        # (other keys) would answer in this one's place. One just stopped may still be
        # listed for some seconds, so wait for it to leave the graph.
        def single() -> bool:
            return session.node.count_services(client.srv_name) <= 1
        if not session.spin_for(args.timeout, single):
            raise ToolError(f"{session.node.count_services(client.srv_name)} nodes serve "
                            f"'{client.srv_name}' on this ROS_DOMAIN_ID "
                            f'({_servers(session.node, client.srv_name)}): another run is '
                            'on this domain; stop it, or use another ROS_DOMAIN_ID')
        request = (clients.reset_request() if args.command == 'reset'
                   else clients.pause_request(args.command == 'pause'))
        future = client.call_async(request)
        if not session.spin_for(args.timeout, future.done):
            raise ToolError(f"service '{client.srv_name}' did not answer within "
                            f'{args.timeout:g} s')
        res = future.result()
    if not res.success:
        print(f'{args.prog}: {args.command} {res.message}', file=sys.stderr)
        return EXIT_ERROR
    print(res.message)
    return EXIT_OK


def _servers(node: Any, service: str) -> str:
    """The nodes that serve ``service``, as this node sees the graph."""
    names = []
    for name, ns in node.get_node_names_and_namespaces():
        try:
            served = node.get_service_names_and_types_by_node(name, ns)
        except Exception:         # the node left between the two graph queries
            continue
        if any(srv == service for srv, _types in served):
            names.append(f"{ns.rstrip('/')}/{name}")
    return ', '.join(sorted(set(names))) or 'names unknown'


def build_parser(prog: str = PROG) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name, text in (('pause', 'pause the simulation (no stepping, no /clock)'),
                       ('resume', 'resume a paused simulation'),
                       ('reset', 'new random poses for the same robots (time goes on)')):
        p = sub.add_parser(name, help=text, description=f'{text[0].upper()}{text[1:]}.')
        p.add_argument('--keys', metavar='FILE',
                       help="the operator key file (RUN/keys/operator.keys) to sign with; "
                       'without it the request goes unsigned (auth off only)')
        p.add_argument('--timeout', type=nonnegative_float, default=10.0, metavar='S',
                       help='seconds to wait for the service and for its answer (default: 10)')
        p.set_defaults(func=cmd_control, prog=f'{prog} {name}')
    return parser


def main(argv: Optional[Sequence[str]] = None, prog: str = PROG) -> int:
    return run(build_parser(prog), argv)


if __name__ == '__main__':
    sys.exit(main())
