"""``scripts/ros2``: the ros2 command line for what cannot be installed here.

ros2cli, launch and rosbag2 are not on PyPI (docs/architecture.md section 2). This package
gives the verbs the project needs, with ros2cli's flags and output shapes where they
overlap: ``topic`` (list, info, echo, hz, pub), ``node`` (list, info), ``param`` (list,
get, set), ``service`` (list, type, call) and ``bag`` (record, info, play; MCAP).

    python -m swarm_bringup.ros2cli topic list -t     (scripts/ros2 sources env.sh)
"""

from __future__ import annotations

import importlib
import sys
from typing import Optional, Sequence

VERBS = {
    'topic': 'list, info, echo, hz and pub: inspect and publish topics',
    'node': 'list and info: the nodes of the graph',
    'param': "list, get and set: nodes' parameters",
    'service': 'list, type and call: services (e.g. std_srvs Trigger, SetBool)',
    'bag': 'record, info and play: MCAP bags in rosbag2 layout',
    'bridge': "pause, resume and reset: the sim bridge's control services, signed with "
              'the operator key (--keys RUN/keys/operator.keys)',
}

USAGE = 'usage: ros2 [-h] VERB ...\n'


def _help() -> str:
    lines = [USAGE, 'The ros2 command line for what cannot be installed here (a subset of '
             'ros2cli). Uses ROS_DOMAIN_ID and the other ROS environment variables like '
             'any node.', '', 'verbs:']
    lines += [f'  {verb:<9} {text}' for verb, text in VERBS.items()]
    lines += ['', "Call `ros2 VERB -h` for a verb's commands."]
    return '\n'.join(lines)


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ('-h', '--help'):
        print(_help())
        return 0 if args else 2
    verb, rest = args[0], args[1:]
    if verb not in VERBS:
        print(f"ros2: error: unknown verb '{verb}' (choose from {', '.join(VERBS)})",
              file=sys.stderr)
        return 2
    module = importlib.import_module(f'{__name__}.{verb}')
    return module.main(rest, prog=f'ros2 {verb}')
