"""swarm_pso_node/ros/waitloop.py is the one module on rclpy's private API; this fails loudly
when rclpy changes under it, and when another module starts using private rclpy."""
from __future__ import annotations

import re
from importlib.metadata import version
from pathlib import Path

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.service import Service
from rclpy.signals import SignalHandlerGuardCondition
from rclpy.subscription import Subscription
from std_msgs.msg import String
from std_srvs.srv import Trigger

from swarm_pso_node.ros import waitloop

ROOT = Path(__file__).resolve().parents[2]


def test_rclpy_is_the_version_the_private_api_was_checked_against() -> None:
    installed = version('ros-rclpy')        # the wheel that ships rclpy (requirements.txt)
    assert installed == waitloop.RCLPY_VERSION, (
        f'rclpy {installed} is installed, swarm_pso_node/ros/waitloop.py was checked against '
        f'{waitloop.RCLPY_VERSION}: re-check its private API use ({", ".join(waitloop.PRIVATE_API)}), '
        f'run tests/node and bash scripts/bench.sh, then update RCLPY_VERSION')


def test_every_private_name_the_wait_loop_uses_exists(rclpy_context) -> None:
    node = Node('waitloop_api_probe', context=rclpy_context)
    try:
        sub = node.create_subscription(String, '/waitloop_probe', lambda _m: None, 1, raw=True)
        srv = node.create_service(Trigger, '/waitloop_probe_srv', lambda q, r: r)
        guard = SignalHandlerGuardCondition(context=rclpy_context)
        objects = {'WaitSet': _rclpy.WaitSet(1, 1, 0, 0, 1, 0, rclpy_context.handle),
                   'Subscription': sub, 'Service': srv, 'SignalHandlerGuardCondition': guard}
        assert isinstance(sub, Subscription) and isinstance(srv, Service)
        for name in waitloop.PRIVATE_API:
            if name.startswith('rclpy.'):
                continue
            head, *path = name.split('.')
            value = objects[head]
            for attr in path:
                assert hasattr(value, attr), f'rclpy changed: {name} is gone ({attr})'
                value = getattr(value, attr)
        assert sub.handle.take_message(String, True) is None      # nothing published
        guard.destroy()
    finally:
        node.destroy_node()


def test_no_other_module_uses_private_rclpy() -> None:
    pattern = re.compile(r'rclpy\.impl|_rclpy\b|\.handle\.(take_message|service_take_request'
                         r'|pointer)|rclpy_implementation')
    offenders = []
    for package in ('swarm_pso_node', 'sim_bridge', 'hw_bridge'):
        for path in (ROOT / package).rglob('*.py'):
            if path.name == 'waitloop.py' or 'build' in path.parts:
                continue
            if pattern.search(path.read_text()):
                offenders.append(str(path.relative_to(ROOT)))
    assert offenders == [], f'private rclpy API outside waitloop.py: {offenders}'
