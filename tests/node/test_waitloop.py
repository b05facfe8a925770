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


def test_a_handler_may_remove_and_destroy_another_ready_subscription(rclpy_context) -> None:
    """The learner closes its catch-up reader from the proximity handler; when both were
    ready in one wake-up, the loop used to take from the destroyed one (RCLError
    "subscription pointer is invalid", seen once in a hand-over run)."""
    import time
    from rclpy.qos import QoSProfile
    node = Node('waitloop_remove_probe', context=rclpy_context)
    try:
        qos = QoSProfile(depth=10)
        pub = node.create_publisher(String, '/waitloop_remove', qos)
        loop = waitloop.WaitLoop(node)
        got: dict[str, int] = {'a': 0, 'b': 0}
        subs = {}

        def on_a(_data: bytes) -> None:
            got['a'] += 1
            if 'b' in subs:
                loop.remove(subs['b'])
                node.destroy_subscription(subs.pop('b'))

        def on_b(_data: bytes) -> None:
            got['b'] += 1
        # b is registered after a, so within one wake-up a's handler runs first.
        loop.add(node.create_subscription(String, '/waitloop_remove', lambda _m: None, qos,
                                          raw=True), on_a)
        subs['b'] = node.create_subscription(String, '/waitloop_remove', lambda _m: None, qos,
                                             raw=True)
        loop.add(subs['b'], on_b)
        deadline = time.monotonic() + 10
        while pub.get_subscription_count() < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        for _ in range(3):
            pub.publish(String(data='x'))
        time.sleep(0.2)                       # both subscriptions hold messages now
        while got['a'] < 3 and time.monotonic() < deadline:
            loop.spin_once(0.1)
        assert got['a'] == 3 and 'b' not in subs
        loop.destroy()
    finally:
        node.destroy_node()
